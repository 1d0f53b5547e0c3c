import numpy as np
import pytest
from we_common.episode_seeds import PLANNER_SEED_HIGH, episode_seeds


def test_the_seeds_are_the_three_children_of_the_seed_sequence_of_seed_and_index():
    scene, planner, operator = np.random.SeedSequence(5, spawn_key=(2,)).spawn(3)
    seeds = episode_seeds(5, 2)
    assert seeds.scene == int(scene.generate_state(1, dtype=np.uint32)[0])
    assert seeds.planner == int(np.random.default_rng(planner).integers(0, PLANNER_SEED_HIGH))
    expected = np.random.default_rng(operator).random(4)
    np.testing.assert_array_equal(seeds.operator_rng().random(4), expected)


def test_each_operator_rng_starts_the_stream_from_its_beginning():
    seeds = episode_seeds(0, 0)
    assert seeds.operator_rng().random() == seeds.operator_rng().random()


@pytest.mark.parametrize(("a", "b"), [((0, 0), (0, 1)), ((0, 1), (1, 0)), ((3, 0), (4, 0))])
def test_other_seeds_or_indices_give_other_episodes(a, b):
    first, second = episode_seeds(*a), episode_seeds(*b)
    assert first.scene != second.scene
    assert first.planner != second.planner
    assert first.operator_rng().random() != second.operator_rng().random()


def test_seeds_lie_in_the_nodes_ranges():
    for index in range(20):
        seeds = episode_seeds(7, index)
        assert 0 <= seeds.scene < 2**32
        assert 0 <= seeds.planner < PLANNER_SEED_HIGH


@pytest.mark.parametrize(
    ("seed", "index", "match"),
    [(-1, 0, "seed must be an int >= 0, got -1"), (0, -2, "index must be"), (True, 0, "seed"),
     (0, 1.0, "index")],
)  # fmt: skip
def test_a_negative_or_non_integer_seed_or_index_is_refused(seed, index, match):
    with pytest.raises(ValueError, match=match):
        episode_seeds(seed, index)
