"""we_common.dds: a private ROS domain per process, inherited by children, loopback-only DDS.

The conftest imports we_common.testing, so this process is isolated already (``DDS``). Child
processes get the whole environment (the ROS wheels' bootstrapper needs ``LD_LIBRARY_PATH``
beside its marker); "another domain" means an environment without the isolation marker, so that
the child takes a domain of its own. Every child is bounded in time and killed by its handle.
"""

from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest
from std_msgs.msg import String
from we_common import testing
from we_common.dds import DOMAIN_IDS, LOCALHOST_PROFILE_XML, MARKER, isolate

NS = "{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}"
TOPIC = "/we_common_test/chatter"
CHILD_TIMEOUT_S = 30.0

# Takes a domain (or keeps an inherited one), prints it, holds it until stdin closes.
HOLD_A_DOMAIN = """
import sys
from we_common.dds import isolate
isolation = isolate()
print(isolation.domain_id, isolation.inherited, flush=True)
sys.stdin.read()
"""
# Publishes its domain id on TOPIC every 20 ms for at most argv[1] seconds.
TALKER = f"""
import os, sys, time
from we_common.dds import isolate
isolate()
import rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("we_common_test_talker")
publisher = node.create_publisher(String, {TOPIC!r}, 10)
deadline = time.monotonic() + float(sys.argv[1])
while time.monotonic() < deadline:
    publisher.publish(String(data=os.environ["ROS_DOMAIN_ID"]))
    time.sleep(0.02)
"""
# Listens on TOPIC for argv[1] seconds, then prints its domain, the messages it received and the
# publishers it saw.
LISTENER = f"""
import os, sys, time
from we_common.dds import isolate
isolate()
import rclpy
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("we_common_test_listener")
got = []
node.create_subscription(String, {TOPIC!r}, got.append, 10)
executor = SingleThreadedExecutor()
executor.add_node(node)
publishers = 0
deadline = time.monotonic() + float(sys.argv[1])
while time.monotonic() < deadline:
    executor.spin_once(timeout_sec=0.05)
    publishers = max(publishers, node.count_publishers({TOPIC!r}))
print(os.environ["ROS_DOMAIN_ID"], len(got), publishers, flush=True)
"""


def _environment(*, inherit_domain: bool) -> dict[str, str]:
    env = dict(os.environ)
    if not inherit_domain:
        env.pop(MARKER, None)
        env.pop("ROS_DOMAIN_ID", None)
    return env


def _start(script: str, *args: str, inherit_domain: bool) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-c", script, *args],
        env=_environment(inherit_domain=inherit_domain),
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )


def _stop(process: subprocess.Popen[str]) -> None:
    if process.poll() is None:
        process.kill()
    process.communicate(timeout=CHILD_TIMEOUT_S)


@pytest.fixture
def children():
    started: list[subprocess.Popen[str]] = []

    def start(script: str, *args: str, inherit_domain: bool) -> subprocess.Popen[str]:
        started.append(_start(script, *args, inherit_domain=inherit_domain))
        return started[-1]

    yield start
    for process in started:
        _stop(process)


def _held_domain(process: subprocess.Popen[str]) -> tuple[int, bool]:
    domain, inherited = process.stdout.readline().split()
    return int(domain), inherited == "True"


def test_isolate_sets_a_private_domain_localhost_discovery_and_the_profile():
    stale = {"ROS_LOCALHOST_ONLY", "ROS_STATIC_PEERS", "FASTDDS_DEFAULT_PROFILES_FILE"}
    env = dict.fromkeys(stale, "1")
    isolation = isolate(env)
    assert isolation.domain_id in DOMAIN_IDS
    assert env["ROS_DOMAIN_ID"] == env[MARKER] == str(isolation.domain_id)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert env["RMW_IMPLEMENTATION"] == "rmw_fastrtps_cpp"
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(isolation.profile_path)
    assert isolation.profile_path.read_text(encoding="utf-8") == LOCALHOST_PROFILE_XML
    assert not stale & set(env)


def test_the_test_process_itself_runs_isolated():
    assert os.environ["ROS_DOMAIN_ID"] == str(testing.DDS.domain_id)
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert os.environ["ROS_PYTHON_CHECK_FIELDS"] == "1"


def test_isolating_again_in_the_same_process_keeps_its_domain():
    assert isolate({}).domain_id == testing.DDS.domain_id


def test_two_processes_isolated_at_once_get_two_domains_other_than_ours(children):
    first = children(HOLD_A_DOMAIN, inherit_domain=False)
    second = children(HOLD_A_DOMAIN, inherit_domain=False)
    (a, a_inherited), (b, b_inherited) = _held_domain(first), _held_domain(second)
    assert len({a, b, testing.DDS.domain_id}) == 3
    assert (a_inherited, b_inherited) == (False, False)


def test_a_child_started_with_an_isolated_environment_keeps_its_domain(children):
    child = children(HOLD_A_DOMAIN, inherit_domain=True)
    assert _held_domain(child) == (testing.DDS.domain_id, True)


def test_the_profile_is_well_formed_and_allows_only_loopback_udp_and_shared_memory():
    root = ET.fromstring(LOCALHOST_PROFILE_XML)  # raises on malformed XML
    transports = root.findall(f"{NS}profiles/{NS}transport_descriptors/{NS}transport_descriptor")
    kinds = {t.findtext(f"{NS}transport_id"): t.findtext(f"{NS}type") for t in transports}
    assert sorted(kinds.values()) == ["SHM", "UDPv4"]
    addresses = [a.text for a in root.iter(f"{NS}address")]
    assert addresses == ["127.0.0.1"]
    (participant,) = root.iter(f"{NS}participant")
    assert participant.get("is_default_profile") == "true"
    rtps = participant.find(f"{NS}rtps")
    used = [t.text for t in rtps.findall(f"{NS}userTransports/{NS}transport_id")]
    assert sorted(used) == sorted(kinds)
    assert rtps.findtext(f"{NS}useBuiltinTransports") == "false"


def test_a_publisher_in_a_child_reaches_a_subscriber_here(make_node, spin_until, children):
    got: list[String] = []
    make_node("we_common_test_subscriber").create_subscription(String, TOPIC, got.append, 10)
    talker = children(TALKER, "20", inherit_domain=True)
    assert spin_until(lambda: got or talker.poll() is not None, timeout_sec=CHILD_TIMEOUT_S)
    assert got, f"no message from the talker (exit status {talker.poll()})"
    assert got[0].data == str(testing.DDS.domain_id)


def test_a_process_in_another_domain_sees_neither_our_publisher_nor_its_messages(
    make_node, spin_until, children
):
    node = make_node("we_common_test_publisher")
    publisher = node.create_publisher(String, TOPIC, 10)
    node.create_timer(0.02, lambda: publisher.publish(String(data="ours")))
    listener = children(LISTENER, "3", inherit_domain=False)
    assert spin_until(lambda: listener.poll() is not None, timeout_sec=CHILD_TIMEOUT_S)
    domain, received, publishers = (int(v) for v in listener.stdout.read().split())
    assert domain != testing.DDS.domain_id
    assert (received, publishers) == (0, 0)
