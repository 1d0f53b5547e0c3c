"""Keep a process's DDS traffic on this machine, in a ROS domain of its own.

:func:`isolate` sets, in an environment mapping (``os.environ`` by default):

* ``ROS_DOMAIN_ID``: a domain no other isolated process on this machine holds (a lock file per
  domain, held for the life of the process), so two test runs never see each other;
* ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (``ROS_LOCALHOST_ONLY`` is deprecated in Jazzy and
  removed, as is ``ROS_STATIC_PEERS``);
* ``FASTRTPS_DEFAULT_PROFILES_FILE``: a Fast DDS profile whose only transports are UDPv4 on
  127.0.0.1 and shared memory, so no packet leaves the loopback interface (this Fast DDS, 2.14,
  reads ``FASTRTPS_DEFAULT_PROFILES_FILE``, not ``FASTDDS_DEFAULT_PROFILES_FILE``);
* ``RMW_IMPLEMENTATION=rmw_fastrtps_cpp``, the middleware the profile is written for.

Child processes inherit the environment and so the domain: a process started with an isolated
environment (``WE_DDS_ISOLATED`` names its domain) keeps it when it calls :func:`isolate` itself.
Pass the whole environment to children (the ROS wheels' bootstrapper needs ``LD_LIBRARY_PATH``
beside its marker variable). Nothing here imports rclpy; call :func:`isolate` before
``rclpy.init`` reads the environment.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
from collections.abc import MutableMapping
from dataclasses import dataclass
from pathlib import Path
from typing import IO

__all__ = [
    "DOMAIN_IDS",
    "LOCALHOST_PROFILE_XML",
    "MARKER",
    "DdsIsolation",
    "DdsIsolationError",
    "isolate",
]

# Fast DDS maps domain d to UDP ports 7400 + 250 d (+ offsets): 232 is the highest that fits in
# 16 bits. Below 100 are the domains people use by hand (0 is the default).
DOMAIN_IDS = range(100, 233)
MARKER = "WE_DDS_ISOLATED"
PROFILE_NAME = "we_common_fastdds_localhost.xml"

LOCALHOST_PROFILE_XML = """\
<?xml version="1.0" encoding="UTF-8"?>
<!-- we_common.dds: every DDS packet of this process stays on this machine. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>we_loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>we_shared_memory</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="we_localhost_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>we_loopback_udp</transport_id>
          <transport_id>we_shared_memory</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
"""

# The lock of the domain this process holds: open for the life of the process.
_held: dict[int, IO[str]] = {}


class DdsIsolationError(RuntimeError):
    """No private domain could be had (every domain in :data:`DOMAIN_IDS` is held)."""


@dataclass(frozen=True, slots=True)
class DdsIsolation:
    """The domain and profile an environment was given."""

    domain_id: int
    profile_path: Path
    inherited: bool  # True: kept from the parent process's isolated environment


def _lock_dir() -> Path:
    return Path(tempfile.gettempdir())


def _write_profile(directory: Path) -> Path:
    """The profile file, written atomically (several processes may write it at once)."""
    path = directory / PROFILE_NAME
    try:
        if path.read_text(encoding="utf-8") == LOCALHOST_PROFILE_XML:
            return path
    except OSError:
        pass
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=".we_common_profile_", suffix=".xml")
    with os.fdopen(fd, "w", encoding="utf-8") as out:
        out.write(LOCALHOST_PROFILE_XML)
    os.replace(tmp, path)
    return path


def _acquire_domain(directory: Path) -> int:
    """The first domain of :data:`DOMAIN_IDS` whose lock this process can take."""
    for domain in DOMAIN_IDS:
        if domain in _held:
            return domain
        lock = open(directory / f"we_common_ros_domain_{domain}.lock", "a", encoding="utf-8")  # noqa: SIM115
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            lock.close()
            continue
        _held[domain] = lock
        return domain
    raise DdsIsolationError(
        f"every ROS domain in {DOMAIN_IDS.start}..{DOMAIN_IDS.stop - 1} is held by another "
        f"isolated process (lock files in {directory})"
    )


def isolate(environ: MutableMapping[str, str] | None = None) -> DdsIsolation:
    """Isolate ``environ`` (default ``os.environ``) in place; see the module docstring.

    A new domain is taken unless ``environ`` was already isolated by a parent process (its
    ``WE_DDS_ISOLATED`` equals its ``ROS_DOMAIN_ID``), which is then kept.
    """
    env = os.environ if environ is None else environ
    directory = _lock_dir()
    profile = _write_profile(directory)
    inherited_domain = env.get(MARKER)
    inherited = inherited_domain is not None and inherited_domain == env.get("ROS_DOMAIN_ID")
    domain = int(inherited_domain) if inherited else _acquire_domain(directory)
    for stale in ("ROS_LOCALHOST_ONLY", "ROS_STATIC_PEERS", "FASTDDS_DEFAULT_PROFILES_FILE"):
        env.pop(stale, None)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
    env["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    env[MARKER] = str(domain)
    return DdsIsolation(domain_id=domain, profile_path=profile, inherited=inherited)
