"""rclpy.callback_groups (Jazzy). The double runs every callback in one thread, in order,
which satisfies both group kinds; the groups are kept so node code runs unchanged."""

from __future__ import annotations

from .unimplemented import module_getattr

__all__ = ["CallbackGroup", "MutuallyExclusiveCallbackGroup", "ReentrantCallbackGroup"]


class CallbackGroup:
    def __init__(self) -> None:
        self.entities: list = []

    def add_entity(self, entity) -> None:
        self.entities.append(entity)

    def has_entity(self, entity) -> bool:
        return entity in self.entities

    def can_execute(self, entity) -> bool:
        return True

    def beginning_execution(self, entity) -> bool:
        return True

    def ending_execution(self, entity) -> None:
        return None


class ReentrantCallbackGroup(CallbackGroup):
    """Callbacks of this group may run in parallel (one at a time in the double)."""


class MutuallyExclusiveCallbackGroup(CallbackGroup):
    """At most one callback of this group runs at a time."""


__getattr__ = module_getattr("rclpy.callback_groups", [])
