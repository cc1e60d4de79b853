"""Tasks as objects: the parser chooses the task once, and a record read back names the same
task, which gives its batch row and its verdict."""

from __future__ import annotations

from cli_helpers import ROOT
from conftest import CONFIGS, absolute_run
from helpers import pioneer_run

from nhplan.config import parse_run

PIONEER = str(ROOT / "urdf" / "pioneer2dx.urdf")


def pioneer_plan(**task) -> dict:
    return pioneer_run(PIONEER, **task)


def test_parser_chooses_the_task_object_once():
    from nhplan.tasks import (
        EndogenousImmobilization,
        HolonomicImmobilization,
        PlanTask,
        for_record,
    )

    plan = parse_run(pioneer_plan(), base_dir=ROOT)
    endo = parse_run(absolute_run(CONFIGS / "pioneer_immobilization.yaml"), base_dir=ROOT)
    holo = parse_run(absolute_run(CONFIGS / "arm3r_immobilization.yaml"), base_dir=ROOT)
    assert type(plan.task) is PlanTask and plan.task.kind == "plan"
    assert type(endo.task) is EndogenousImmobilization and endo.task.kind == "immobilize"
    assert type(holo.task) is HolonomicImmobilization and holo.task.kind == "immobilize"
    assert holo.holonomic_immobilization and not endo.holonomic_immobilization
    for cfg in (plan, endo, holo):  # a record read back gives the same class
        assert for_record({"task": cfg.task.kind, "system": cfg.robot.system}) is type(cfg.task)
    assert len(plan.task.goal) == 3 and not hasattr(endo.task, "goal")  # each its own input
    assert len(endo.task.f0) > 0 and not hasattr(plan.task, "f0")


def test_task_summary_fields_from_a_record():
    from nhplan.tasks import for_record

    plan = {"task": "plan", "system": "rolling_ball", "converged": False, "iterations": 7,
            "error": 0.5, "wall_time_s": 1.0}  # fmt: skip
    fields = for_record(plan).summary_fields(plan, True, "max_iterations (7)")
    assert fields == {
        "status": "not_converged", "converged": False, "iterations": 7, "error": 0.5,
        "wall_time_s": 1.0, "message": "max_iterations (7)",
    }  # fmt: skip
    imm = {"task": "immobilize", "system": "manipulator", "max_drift": 1e-9, "wall_time_s": 2.0}
    assert for_record(imm).summary_fields(imm, False, "singular") == {
        "status": "incomplete", "max_drift": 1e-9, "wall_time_s": 2.0, "message": "singular",
    }  # fmt: skip
    assert not for_record(imm).succeeded(imm, False) and for_record(imm).succeeded(imm, True)
