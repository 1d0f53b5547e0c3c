"""The in-memory middleware of one Context: endpoints by resolved name, and the wake-up signal.

A published message is copied into the queue of every subscription on the same resolved name
whose message type and QoS match, and waiting executors are woken. Services and clients
meet by resolved name and service type the same way.
"""

from __future__ import annotations

import copy
import threading
from collections import defaultdict

from .messages import message_type_name
from .qos import _compatible

__all__ = ["Graph"]


class Graph:
    def __init__(self) -> None:
        self.lock = threading.RLock()
        self.changed = threading.Condition(self.lock)
        self.publishers: dict[str, list] = defaultdict(list)
        self.subscriptions: dict[str, list] = defaultdict(list)
        self.services: dict[str, list] = defaultdict(list)
        self.clients: dict[str, list] = defaultdict(list)
        self.nodes: list = []

    def wake(self) -> None:
        with self.changed:
            self.changed.notify_all()

    # -- topics ------------------------------------------------------------------------------
    def add_publisher(self, publisher) -> None:
        with self.lock:
            self.publishers[publisher.topic_name].append(publisher)

    def add_subscription(self, subscription) -> None:
        with self.lock:
            self.subscriptions[subscription.topic_name].append(subscription)
            if subscription.qos_profile._is_transient_local():
                for publisher in self._matching_publishers(subscription):
                    for message in publisher._history:
                        subscription._enqueue(copy.deepcopy(message))
        self.wake()

    def remove(self, table: dict[str, list], entity) -> None:
        with self.lock:
            entities = table.get(entity_name(entity), [])
            if entity in entities:
                entities.remove(entity)
        self.wake()

    def _matching_publishers(self, subscription) -> list:
        wanted = message_type_name(subscription.msg_type)
        return [
            p
            for p in self.publishers.get(subscription.topic_name, [])
            if message_type_name(p.msg_type) == wanted
            and _compatible(p.qos_profile, subscription.qos_profile)
        ]

    def deliver(self, publisher, message) -> None:
        type_name = message_type_name(publisher.msg_type)
        with self.lock:
            for subscription in list(self.subscriptions.get(publisher.topic_name, [])):
                if message_type_name(subscription.msg_type) != type_name:
                    continue
                if not _compatible(publisher.qos_profile, subscription.qos_profile):
                    continue
                subscription._enqueue(message.__deepcopy__(None))
            self.changed.notify_all()

    def count(self, table: dict[str, list], name: str) -> int:
        with self.lock:
            return len(table.get(name, []))

    def topic_names_and_types(self) -> list[tuple[str, list[str]]]:
        with self.lock:
            names: dict[str, set[str]] = defaultdict(set)
            for table in (self.publishers, self.subscriptions):
                for name, entities in table.items():
                    for entity in entities:
                        names[name].add(message_type_name(entity.msg_type))
            return sorted((n, sorted(t)) for n, t in names.items() if t)

    # -- services ----------------------------------------------------------------------------
    def add_service(self, service) -> None:
        with self.lock:
            self.services[service.srv_name].append(service)
        self.wake()

    def add_client(self, client) -> None:
        with self.lock:
            self.clients[client.srv_name].append(client)

    def find_service(self, client):
        wanted = message_type_name(client.srv_type)
        with self.lock:
            for service in self.services.get(client.srv_name, []):
                if message_type_name(service.srv_type) == wanted:
                    return service
        return None

    def wait(self, timeout: float | None) -> None:
        with self.changed:
            self.changed.wait(timeout)


def entity_name(entity) -> str:
    return getattr(entity, "topic_name", None) or entity.srv_name
