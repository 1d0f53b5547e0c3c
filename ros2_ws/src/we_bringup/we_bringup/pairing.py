"""Which filtered twist answers which human twist: one rule, for the bag summary
(:func:`we_bringup.summary.summarize_bag`) and the live episode supervisor
(:class:`we_bringup.episodes.EpisodeTracker`), so that both count the same steps and the same
unanswered human twists.

:func:`pair_outputs_with_inputs` is the matching (see its docstring); :func:`pair_twists` adds the
counting: a human twist without output counts as unanswered only when it was received between the
first and the last filtered twist received (a subscriber, the recorder or the supervisor, sees each
topic from when it appears, and a run or an episode cuts both off at some moment).

Why one rule: the supervisor used to pair on arrival, each filtered twist with the newest human
twist it had received stamped at or before it. When a filtered twist reached it before the human
twist it answers (two publishers, two DDS paths; with ``/clock`` both stamped in the same 1/60 s
tick), that answer found nothing to pair with and the next answer took two human twists, one of
them "unanswered", while the bag's matching paired them all.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from we_filter.parameters import PARAMETERS as FILTER_PARAMETERS

from we_bringup.errors import BringupError

__all__ = ["MAX_LATENCY_NS", "NS_PER_S", "Pairing", "pair_outputs_with_inputs", "pair_twists"]

NS_PER_S = 1_000_000_000
# we_filter's default human_timeout_s: no step answers a human twist older than this.
MAX_LATENCY_NS = round(
    next(spec.default for spec in FILTER_PARAMETERS if spec.name == "human_timeout_s") * NS_PER_S
)


def pair_outputs_with_inputs(
    input_stamps_ns: Sequence[int],
    input_receipts_ns: Sequence[int],
    output_stamps_ns: Sequence[int],
    max_latency_ns: int = MAX_LATENCY_NS,
) -> tuple[list[tuple[int, int]], int, int]:
    """Pair each filtered twist with the human twist that caused it.

    Per human twist, sorted by stamp: its ``header.stamp`` (when the hand tracker read the
    frame) and when a subscriber (the recorder, a test's probe) received it. Per filtered twist,
    sorted: its ``header.stamp``, the filter's clock at the step (``output_stamp: now``), which
    is when the filter received the human twist. All on one clock.

    What is known of the filter: it steps once per human twist, in arrival order, which is frame
    order; it stamps the output at or after the frame and less than ``max_latency_ns`` after it
    (its ``human_timeout_s``, default 0.2 s: an older input is dropped); and it received the
    input when the subscriber did, give or take both processes' scheduling. So the pairs are
    the order-preserving matching (output k answers an earlier human twist than output k + 1
    does) of those candidates that maximises the sum of ``max_latency_ns - |output stamp -
    input receipt|``: as many pairs as the order allows, then the closest in receive time. A
    dropped input never shifts the pairs after it (each shifted pair would be a human period
    off), and two jittered neighbours pair the right way round. Outputs left over are the
    dead-man's and clock jumps' zeros (stamped at least the timeout after the last input) or
    answers to inputs not recorded; inputs left over were dropped or their output not recorded.

    Returns ``(pairs as (input index, output index) in order, unpaired inputs, unpaired
    outputs)``.
    """
    inputs = np.asarray(input_stamps_ns, dtype=np.int64)
    receipts = np.asarray(input_receipts_ns, dtype=np.int64)
    outputs = np.asarray(output_stamps_ns, dtype=np.int64)
    if receipts.shape != inputs.shape:
        raise BringupError(f"{len(inputs)} input stamps but {len(receipts)} receive times")
    # Maximum-weight chain of candidate pairs increasing in both indices: outputs in order, a
    # Fenwick tree over input indices holding the best chain ending at or before each input.
    size = len(inputs)
    tree_value = [0] * (size + 1)
    tree_node = [-1] * (size + 1)
    nodes: list[tuple[int, int, int]] = []  # (input, output, previous node)

    def best_before(i: int) -> tuple[int, int]:  # best chain over inputs < i
        value, node, k = 0, -1, i
        while k > 0:
            if tree_value[k] > value:
                value, node = tree_value[k], tree_node[k]
            k -= k & -k
        return value, node

    def offer(i: int, value: int, node: int) -> None:
        k = i + 1
        while k <= size:
            if value > tree_value[k]:
                tree_value[k], tree_node[k] = value, node
            k += k & -k

    best_value, best_node = 0, -1
    for j, stamp in enumerate(outputs):
        low = int(np.searchsorted(inputs, stamp - max_latency_ns, side="right"))
        high = int(np.searchsorted(inputs, stamp, side="right"))
        chains = []
        for i in range(low, high):
            before, node = best_before(i)
            skew = min(abs(int(stamp) - int(receipts[i])), max_latency_ns - 1)
            chains.append((i, before + max_latency_ns - skew, node))
        for i, value, node in chains:  # after the queries: one output pairs at most once
            nodes.append((i, j, node))
            offer(i, value, len(nodes) - 1)
            if value > best_value:
                best_value, best_node = value, len(nodes) - 1
    pairs: list[tuple[int, int]] = []
    node = best_node
    while node >= 0:
        i, j, node = nodes[node]
        pairs.append((i, j))
    pairs.reverse()
    return pairs, len(inputs) - len(pairs), len(outputs) - len(pairs)


@dataclass(frozen=True, slots=True)
class Pairing:
    """The steps of :func:`pair_twists`: ``pairs`` as (human index, filtered index) into the
    caller's sequences, in stamp order; ``unanswered`` human twists without output received
    between the first and the last filtered twist; ``unpaired_filtered`` filtered twists
    without human twist (dead-man and repeat outputs, zeros after a stop)."""

    pairs: tuple[tuple[int, int], ...]
    unanswered: int
    unpaired_filtered: int


def pair_twists(
    human: Sequence[tuple[int, int]],
    filtered: Sequence[tuple[int, int]],
    max_latency_ns: int = MAX_LATENCY_NS,
) -> Pairing:
    """Pair ``filtered`` twists with the ``human`` twists they answer, each given as
    ``(header stamp, receive time)`` in ns on one clock, in any order
    (:func:`pair_outputs_with_inputs` on them sorted by stamp); see :class:`Pairing`."""
    by_stamp_h = sorted(range(len(human)), key=lambda i: human[i][0])
    by_stamp_f = sorted(range(len(filtered)), key=lambda j: filtered[j][0])
    sorted_pairs, lone_human, lone_filtered = pair_outputs_with_inputs(
        [human[i][0] for i in by_stamp_h],
        [human[i][1] for i in by_stamp_h],
        [filtered[j][0] for j in by_stamp_f],
        max_latency_ns,
    )
    pairs = tuple((by_stamp_h[i], by_stamp_f[j]) for i, j in sorted_pairs)
    if filtered:
        first = min(received for _, received in filtered)
        last = max(received for _, received in filtered)
        paired = {i for i, _ in pairs}
        lone_human = sum(
            1
            for i, (_, received) in enumerate(human)
            if first <= received <= last and i not in paired
        )
    return Pairing(pairs, lone_human, lone_filtered)
