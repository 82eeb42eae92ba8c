"""Issue 11 leftovers, item 2: every public frozen result raises the typed FrozenResultError on assignment.

Before, ``Lowering`` (a PlanReport's lowerings) and ``CurvatureKnots`` raised a bare
``dataclasses.FrozenInstanceError``, as did the other frozen results of the planning, robot, sim and analysis stages
(ReferencePlan, SCurvePlan, JointSamples, PerformanceMeasures, PathDynamics, BangBang, AdmissibleRegion, IKSolutions,
SimResult, Vibration). Now each raises :class:`pitom.errors.FrozenResultError` (a PitomError, still a
FrozenInstanceError and an AttributeError) naming the class, the attribute and how to get a changed one.

The frozen dataclasses that stay bare are listed in ``LEFT_BARE`` with the reason; a new frozen dataclass in pitom
must be put on one side or the other (``test_every_frozen_dataclass_is_decided``)."""

from __future__ import annotations

import copy
import dataclasses
import importlib
import pickle
import pkgutil

import numpy as np
import pytest

import pitom
from pitom.errors import FrozenResultError, PitomError
from pitom.path import JointLine
from pitom.planning import CurvatureKnots, plan_segment

TYPED = ["pitom.planning.tvp.Lowering", "pitom.planning.klc.CurvatureKnots", "pitom.planning.reference.ReferencePlan",
         "pitom.planning.scurve.SCurvePlan", "pitom.planning.metrics.JointSamples",
         "pitom.planning.metrics.PerformanceMeasures", "pitom.planning.dynamics.PathDynamics",
         "pitom.planning.dlc.BangBang", "pitom.planning.dlc.AdmissibleRegion", "pitom.robot.ik.IKSolutions",
         "pitom.sim.loop.SimResult", "pitom.analysis.metrics.Vibration",
         # (typed before these leftovers)
         "pitom.planning.tvp.PlanReport", "pitom.planning.tvp.TVPPlan", "pitom.motion.trajectory.MotionSegment",
         "pitom.motion.trajectory.MotionEvent", "pitom.path.blend.BlendReport"]

# Frozen dataclasses left with dataclasses' own FrozenInstanceError: values the caller makes and passes in (settings,
# gains, moves, program text, robot data), not results pitom returns.
LEFT_BARE = {
    "inputs": ["pitom.robot.model.Provenance", "pitom.robot.drive.Drive", "pitom.robot.drive.Limits",
               "pitom.robot.chain.ChainPart", "pitom.robot.modes.Modes", "pitom.robot.modes.LinearModel",
               "pitom.robot.modes.FrequencyResponse", "pitom.robot.ik.OPWParameters", "pitom.job.schemes.Scheme",
               "pitom.job.pipeline.RunOptions", "pitom.shaping.base.Kernel", "pitom.shaping.distortion.PathDistortion",
               "pitom.program.model.Where", "pitom.program.model.RobTarget", "pitom.program.model.JointTarget",
               "pitom.program.model.Speed", "pitom.program.model.Zone", "pitom.program.model.Tool",
               "pitom.program.model.Instruction", "pitom.program.model.Program", "pitom.program.build.Node",
               "pitom.program.compile.ResolvedMove", "pitom.program.compile.CompiledProgram",
               "pitom.sim.extramode.ExtraMode", "pitom.sim.plant.PlantOptions", "pitom.sim.loop.SafetyLimits",
               "pitom.studies.compare.StudyOptions", "pitom.studies.compare.Setup",
               "pitom.studies.compare.CaseResult", "pitom.studies.spc.SmoothTVP", "pitom.control.linkstate.Errors",
               "pitom.control.base.ReferenceSample", "pitom.control.pd.CascadedPDGains",
               "pitom.control.feedforward.MotorReference", "pitom.control.spc.SPCGains",
               "pitom.control.spc.CompositeGains", "pitom.control.fullstate.FullStateGains",
               "pitom.motion.moves.MoveJ", "pitom.motion.moves.MoveL", "pitom.motion.moves.MoveC",
               "pitom.motion.moves.Wait"],
}


def _cls(qualified):
    mod, name = qualified.rsplit(".", 1)
    return getattr(importlib.import_module(mod), name)


def _typed(cls):
    return "FrozenResultError" in (getattr(cls.__setattr__, "__doc__", None) or "")


@pytest.mark.parametrize("qualified", TYPED)
def test_assignment_and_deletion_raise_the_typed_error(qualified):
    cls = _cls(qualified)
    field = dataclasses.fields(cls)[0].name
    inst = object.__new__(cls)  # (the refusal is the class's: no valid instance needed)
    for act, verb in ((lambda: setattr(inst, field, 0.0), "set"), (lambda: delattr(inst, field), "deleted")):
        with pytest.raises(FrozenResultError) as info:
            act()
        msg = str(info.value)
        assert msg.startswith(f"{cls.__name__} is frozen ('{field}' cannot be {verb}): ") and info.value.name == field
        assert isinstance(info.value, (PitomError, AttributeError, dataclasses.FrozenInstanceError))


def test_every_frozen_dataclass_is_decided():
    found = set()
    for info in pkgutil.walk_packages(pitom.__path__, "pitom."):
        mod = importlib.import_module(info.name)
        for name, obj in vars(mod).items():
            if isinstance(obj, type) and obj.__module__ == mod.__name__ and dataclasses.is_dataclass(obj) \
                    and obj.__dataclass_params__.frozen and not name.startswith("_"):
                found.add(f"{mod.__name__}.{name}")
    bare = {q for qs in LEFT_BARE.values() for q in qs}
    assert found == set(TYPED) | bare
    assert {q for q in found if _typed(_cls(q))} == set(TYPED)


def test_real_lowerings_and_knots_keep_equality_hash_pickle():
    r = pitom.load_robot("planar2")
    q0 = r.configurations["start"]
    plan = plan_segment(r, JointLine(q0, q0 + np.array([0.8, -0.6]), robot=r), 50.0, 0.0)
    low = plan.report.lowerings
    assert low, "the requested start speed is lowered (a Lowering to check)"
    ev = low[0]
    with pytest.raises(FrozenResultError, match=r"Lowering is frozen \('new' cannot be set\): plan the segment anew"):
        ev.new = 1.0
    for clone in (pickle.loads(pickle.dumps(ev)), copy.deepcopy(ev), dataclasses.replace(ev)):
        assert clone == ev and hash(clone) == hash(ev) and repr(clone) == repr(ev)
    knots = CurvatureKnots(ds0=0.2)
    with pytest.raises(FrozenResultError, match=r"CurvatureKnots is frozen \('tol' cannot be set\): make another rule"):
        knots.tol = 0.5
    assert knots.tol == 0.02
    for clone in (pickle.loads(pickle.dumps(knots)), copy.copy(knots), dataclasses.replace(knots)):
        assert clone == knots and hash(clone) == hash(knots)
    assert dataclasses.replace(knots, tol=0.5).tol == 0.5
