"""GraspSupervisor, the LeafSystem over the grasp sequence: its ports, the inputs it reads into
Measurements, the periodic update that advances the memory, and its outputs.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator

from adagrasp_drake.control.grasp_sequence import Strategy, initial_memory
from adagrasp_drake.control.messages import NO_ESTIMATE, EstimateRequest, HandCommand, Phase
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.systems.supervisor import GraspSupervisor
from grasp_sequences import (ALL_CONTACT, APPROACH, HOLDING, OPTIONS, Q_START, SPHERE, SPHERE_ARM,
                             SPHERE_NONE, FakeActions, Run, contacts, states)


def _fix_inputs(system, context, *, arm_goal_id=0, arm_done=0, s=None, p=None, contact=None,
                est=NO_ESTIMATE, served=0, arm_v=None, lag=None):
    arm = np.concatenate([Q_START, np.zeros(7) if arm_v is None else arm_v])
    system.GetInputPort("arm_state").FixValue(context, arm)
    system.GetInputPort("arm_goal_id").FixValue(context, [arm_goal_id])
    system.GetInputPort("arm_done").FixValue(context, [arm_done])
    system.GetInputPort("state_function").FixValue(context, states() if s is None else s)
    system.GetInputPort("p_BC_commanded").FixValue(context, np.zeros(15) if p is None else p)
    system.GetInputPort("tracking_error").FixValue(context, np.zeros(5) if lag is None else lag)
    system.GetInputPort("in_contact").FixValue(context, contacts() if contact is None else contact)
    system.GetInputPort("estimate").FixValue(context, AbstractValue.Make(est))
    system.GetInputPort("served_request").FixValue(context, [served])


def _system(memory=None, strategy="adaptive", actions=None, **kwargs):
    actions = actions or FakeActions()
    memory = memory or initial_memory(actions, APPROACH)
    return GraspSupervisor(actions, memory, Strategy.named(strategy), OPTIONS, SPHERE, **kwargs)


def test_system_declares_the_documented_ports():
    system = _system()
    inputs = [system.get_input_port(i).get_name() for i in range(system.num_input_ports())]
    outputs = [system.get_output_port(i).get_name() for i in range(system.num_output_ports())]
    assert inputs == ["arm_state", "arm_goal_id", "arm_done", "state_function", "p_BC_commanded",
                      "tracking_error", "in_contact", "estimate", "served_request"]
    assert outputs == ["hand_command", "arm_goal", "estimate_request", "phase", "done", "memory"]
    sizes = {n: system.GetInputPort(n).size() for n in inputs if n != "estimate"}
    assert sizes == {"arm_state": 14, "arm_goal_id": 1, "arm_done": 1, "state_function": 5,
                     "p_BC_commanded": 15, "tracking_error": 5, "in_contact": 5,
                     "served_request": 1}


def test_system_outputs_of_the_initial_memory():
    system = _system()
    context = system.CreateDefaultContext()
    _fix_inputs(system, context)
    assert system.GetOutputPort("phase").Eval(context)[0] == Phase.APPROACH.index
    assert system.GetOutputPort("done").Eval(context)[0] == 0.0
    assert system.GetOutputPort("estimate_request").Eval(context) == EstimateRequest()
    assert isinstance(system.GetOutputPort("hand_command").Eval(context), HandCommand)
    goal = system.GetOutputPort("arm_goal").Eval(context)
    assert goal.goal_id == 1
    np.testing.assert_array_equal(goal.waypoints, APPROACH.waypoints)
    memory = system.GetOutputPort("memory").Eval(context)
    assert memory is system.memory(context) and memory.phase is Phase.APPROACH
    output = system.AllocateOutput()
    system.CalcOutput(context, output)
    assert output.get_vector_data(system.GetOutputPort("phase").get_index()).GetAtIndex(0) == 0


def test_system_measurements_read_every_input():
    system = _system()
    context = system.CreateDefaultContext()
    context.SetTime(1.25)
    v = np.full(7, 0.003)
    p = np.arange(15) * 1e-3
    lag = np.linspace(0.0, 0.004, 5)
    _fix_inputs(system, context, arm_goal_id=3, arm_done=1, s=ALL_CONTACT, p=p,
                contact=HOLDING, est=SPHERE_ARM, served=4, arm_v=v, lag=lag)
    m = system.measurements(context)
    assert m.t == 1.25 and m.arm_goal_id == 3 and m.arm_done is True and m.served_request == 4
    np.testing.assert_array_equal(m.arm_q, Q_START)
    np.testing.assert_array_equal(m.arm_v, v)
    np.testing.assert_array_equal(m.state_function, ALL_CONTACT)
    np.testing.assert_array_equal(m.p_BC_commanded, p)
    np.testing.assert_array_equal(m.in_contact, HOLDING)
    np.testing.assert_array_equal(m.tracking_error, lag)
    assert m.estimate == SPHERE_ARM
    _fix_inputs(system, context)
    assert system.measurements(context).estimate == NO_ESTIMATE


def test_system_periodic_update_advances_the_phase():
    system = _system()
    context = system.CreateDefaultContext()
    _fix_inputs(system, context, arm_goal_id=1, arm_done=1)
    simulator = Simulator(system, context)
    simulator.AdvanceTo(0.015)
    memory = system.memory(simulator.get_context())
    # exact: the first update is at the event's offset, t = 0.0, the simulation's start
    assert memory.phase is Phase.PREGRASP and memory.log == ((Phase.APPROACH, 0.0, 0.0),)
    assert system.GetOutputPort("phase").Eval(context)[0] == Phase.PREGRASP.index
    assert system.GetOutputPort("hand_command").Eval(context).mode == "reach"


def test_system_waits_while_the_arm_moves():
    system = _system()
    context = system.CreateDefaultContext()
    _fix_inputs(system, context, arm_goal_id=1, arm_done=0)
    simulator = Simulator(system, context)
    simulator.AdvanceTo(0.05)
    assert system.GetOutputPort("phase").Eval(context)[0] == Phase.APPROACH.index


def test_system_reads_the_estimate_port_and_grasps_on_none():
    run = Run()
    run.to_estimate()
    start = run.memory.phase_start
    system = _system(memory=run.memory, actions=run.actions)
    context = system.CreateDefaultContext()
    # Start and stop between the 0.01 s sample times, so that exactly one update (at about
    # start + 0.1) falls in between whatever the rounding of the times: starting on a sample
    # time, whether its update is taken would hang on the last bit of start + 0.1 and k * 0.01.
    context.SetTime(start + 0.095)
    _fix_inputs(system, context, est=SPHERE_NONE, served=1)
    # exact: an id and 0.0 copied
    assert (system.GetOutputPort("estimate_request").Eval(context)
            == EstimateRequest(1, "all", PoseError()))
    simulator = Simulator(system, context)
    simulator.AdvanceTo(start + 0.105)
    memory = system.memory(context)
    assert memory.phase is Phase.GRASP and memory.estimates == (SPHERE_NONE,)
    assert system.GetOutputPort("hand_command").Eval(context).mode == "grasp"


def test_system_done_output_and_no_update_once_terminal():
    run = Run()
    run.step(OPTIONS.approach_timeout_s + 1.0)
    failed = run.memory
    system = _system(memory=failed)
    context = system.CreateDefaultContext()
    _fix_inputs(system, context, arm_goal_id=1, arm_done=1)
    assert system.GetOutputPort("done").Eval(context)[0] == 1.0
    assert system.GetOutputPort("phase").Eval(context)[0] == Phase.FAILED.index
    Simulator(system, context).AdvanceTo(0.05)
    assert system.memory(context) is failed


@pytest.mark.parametrize("period", [0.0, -0.01, float("nan"), float("inf")])
def test_system_rejects_a_bad_period(period):
    with pytest.raises(ValueError, match="supervisor period must be > 0 s"):
        _system(period=period)
