"""One operator model: the live node (sim_operator) and the offline evaluation (we_evaluation) run
the same code, and no operator implementation remains in we_evaluation."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import numpy as np
import sim_operator
import sim_operator.operator
import sim_operator.session
import we_evaluation
import we_evaluation.episode

WORKSPACE_SRC = Path(__file__).resolve().parents[1] / "ros2_ws" / "src"

EVALUATION_SOURCES = sorted((WORKSPACE_SRC / "we_evaluation" / "we_evaluation").rglob("*.py"))
# What the operator model is made of; a definition of any of these outside sim_operator is a second
# implementation.
MODEL_CLASSES = {"SimulatedOperator", "OperatorProfile", "OperatorTask", "TrackerJitter",
                 "OperatorObservation", "OperatorPhase"}  # fmt: skip
MODEL_NAMES = {"PROFILES", "DEFAULT_PROFILES"}


def test_the_evaluations_episode_loop_builds_sim_operators_simulated_operator():
    assert we_evaluation.episode.SimulatedOperator is sim_operator.operator.SimulatedOperator
    assert we_evaluation.SimulatedOperator is sim_operator.SimulatedOperator
    assert we_evaluation.PROFILES is sim_operator.PROFILES
    assert inspect.getmodule(we_evaluation.episode.SimulatedOperator) is sim_operator.operator


def test_the_node_session_and_the_evaluation_build_the_same_operator_class_and_task():
    assert sim_operator.session.SimulatedOperator is we_evaluation.episode.SimulatedOperator
    assert sim_operator.session.scene_task is we_evaluation.episode.scene_task


def test_the_evaluations_operator_task_is_the_nodes_scene_task():
    class First:  # what operator_task reads of the first observation
        object_position = np.array([0.55, -0.15, 0.1])
        bin_position = np.array([0.45, 0.3, 0.0])

    task = we_evaluation.episode.operator_task(First())
    expected = sim_operator.scene_task(First.object_position, First.bin_position)
    for name in ("grasp_offset", "place_offset", "grasp_quaternion"):
        np.testing.assert_array_equal(getattr(task, name), getattr(expected, name))
    assert (task.approach_height, task.lift_height) == (expected.approach_height,
                                                       expected.lift_height)  # fmt: skip


def test_no_operator_model_is_defined_in_we_evaluation():
    assert not (WORKSPACE_SRC / "we_evaluation" / "we_evaluation" / "operator.py").exists()
    defined = []
    for path in EVALUATION_SOURCES:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
            if isinstance(node, ast.ClassDef) and node.name in MODEL_CLASSES:
                defined.append(f"{path.name}: class {node.name}")
            targets = node.targets if isinstance(node, ast.Assign) else []
            if isinstance(node, ast.AnnAssign):
                targets = [node.target]
            defined += [f"{path.name}: {t.id} =" for t in targets
                        if isinstance(t, ast.Name) and t.id in MODEL_NAMES]  # fmt: skip
    assert not defined, f"an operator model in we_evaluation besides sim_operator's: {defined}"
