"""The OC3 Hywind FMU run by OSP libcosim (libcosimpy), a master independent of fmpy: it parses
modelDescription.xml with FMI Library, unzips the FMU itself and drives the C ABI from C++.

1. Zero offset, 10 steps of 0.1 s: every line's H and fairlead tension equal MAP++'s OpenFAST
   r-test values (the same references tests/system_reference.rs checks the solver against).
2. A surge ramp fed through libcosim's override manipulator, 10 steps: the outputs after every
   step equal fmpy's for the same sequence of fmi2SetReal / fmi2DoStep calls.
"""

import math

import pytest

from libcosimpy.CosimEnums import CosimErrorCode, CosimExecutionState, CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

STEP = 0.1  # s
STEPS = 10
NANOS = 1_000_000_000

# MAP++ r-test summary for OC3 Hywind at zero offset (line 1; all three lines are the same).
MAP_H = 736_939.290  # N
MAP_T_FAIR = 911_089.457  # N
# 40-digit single-line reference for H (single_line.json F01_OC3).
H_40_DIGIT = 736_939.290_139_502_5  # N

LINES = (1, 2, 3)
OUTPUTS = [f"line[{k}].{q}" for k in LINES for q in ("H", "V", "T_fair", "T_anch")] + [
    f"platform.{d}" for d in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
]


@pytest.fixture(autouse=True)
def quiet_libcosim():
    # libcosim logs every FMI Library call at debug level by default.
    log_output_level(CosimLogLevel.WARNING)


def close(a, b, rel):
    return math.isclose(a, b, rel_tol=rel, abs_tol=0.0)


def execution_with(fmu_path):
    execution = CosimExecution.from_step_size(step_size=int(STEP * NANOS))
    slave = CosimLocalSlave(fmu_path=str(fmu_path), instance_name="oc3")
    index = execution.add_local_slave(local_slave=slave)
    assert index == 0, f"add_local_slave returned {index}"
    references = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    # Keep the slave object alive as long as the execution.
    return execution, slave, index, references


def assert_success(execution, steps):
    status = execution.status()
    assert CosimErrorCode(status.error_code) == CosimErrorCode.SUCCESS, status
    assert status.current_time == steps * int(STEP * NANOS), status
    assert CosimExecutionState(status.state) == CosimExecutionState.STOPPED, status


def test_variables_seen_by_libcosim(oc3_pose_fmu):
    execution, _slave, index, references = execution_with(oc3_pose_fmu)
    for name in OUTPUTS + [f"platform.{d}" for d in ("x", "y", "z", "roll", "pitch", "yaw")]:
        assert name in references, f"libcosim does not list {name}"
    assert execution.num_slave_variables(index) == len(references)


def test_zero_offset_ten_steps_match_map_reference(oc3_pose_fmu):
    execution, _slave, index, references = execution_with(oc3_pose_fmu)
    observer = CosimObserver.create_time_series()
    assert execution.add_observer(observer=observer)
    watched = [f"line[{k}].{q}" for k in LINES for q in ("H", "T_fair")]
    for name in watched:
        assert observer.start_time_series(index, references[name], CosimVariableType.REAL)

    assert execution.simulate_until(target_time=STEPS * int(STEP * NANOS)), execution.status()
    assert_success(execution, STEPS)

    for name in watched:
        times, steps, values = observer.time_series_real_samples(
            index, references[name], from_step=1, sample_count=STEPS
        )
        assert list(steps) == list(range(1, STEPS + 1)), f"{name}: steps {steps}"
        assert list(times) == [k * int(STEP * NANOS) for k in range(1, STEPS + 1)], times
        reference = MAP_H if name.endswith(".H") else MAP_T_FAIR
        for step, value in zip(steps, values):
            assert close(value, reference, 1e-6), f"{name} at step {step}: {value} vs MAP++ {reference}"
            if name.endswith(".H"):
                assert close(value, H_40_DIGIT, 1e-9), f"{name} at step {step}: {value}"
        # Nothing moves: every step gives the same value.
        assert len(set(values)) == 1, f"{name}: {values}"


def surge(step):
    """Surge [m] set before step `step` (1-based): a ramp to 10 m."""
    return 1.0 * step


def fmpy_ramp(fmu_path, names):
    """fmpy's outputs after each step of the ramp: fmi2SetReal(platform.x) + fmi2DoStep +
    fmi2GetReal, starting from an initialization at zero pose."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    description = read_model_description(str(fmu_path))
    references = {v.name: v.valueReference for v in description.modelVariables}
    directory = extract(str(fmu_path))
    fmu = FMU2Slave(
        guid=description.guid,
        unzipDirectory=directory,
        modelIdentifier=description.coSimulation.modelIdentifier,
        instanceName="oc3_fmpy",
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    rows = []
    for step in range(1, STEPS + 1):
        fmu.setReal([references["platform.x"]], [surge(step)])
        fmu.doStep(currentCommunicationPoint=(step - 1) * STEP, communicationStepSize=STEP)
        rows.append(fmu.getReal([references[n] for n in names]))
    fmu.terminate()
    fmu.freeInstance()
    return rows


def test_surge_ramp_equals_fmpy(oc3_pose_fmu):
    execution, _slave, index, references = execution_with(oc3_pose_fmu)
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer=observer)
    manipulator = CosimManipulator.create_override()
    assert execution.add_manipulator(manipulator=manipulator)

    output_references = [references[n] for n in OUTPUTS]
    libcosim_rows = []
    for step in range(1, STEPS + 1):
        assert manipulator.slave_real_values(index, [references["platform.x"]], [surge(step)])
        assert execution.step(), execution.status()
        assert observer.last_real_values(index, [references["platform.x"]]) == [surge(step)]
        libcosim_rows.append(observer.last_real_values(index, output_references))
    # Stepped with step(), not simulate_until: the execution is not stopped, only advanced.
    status = execution.status()
    assert CosimErrorCode(status.error_code) == CosimErrorCode.SUCCESS, status
    assert status.current_time == STEPS * int(STEP * NANOS), status

    fmpy_rows = fmpy_ramp(oc3_pose_fmu, OUTPUTS)
    for step, (ours, theirs) in enumerate(zip(libcosim_rows, fmpy_rows), start=1):
        for name, a, b in zip(OUTPUTS, ours, theirs):
            scale = max(abs(x) for x in theirs[:12]) if name.startswith("line") else max(
                abs(x) for x in theirs[12:]
            )
            assert abs(a - b) <= 1e-12 * max(abs(b), scale), (
                f"step {step} ({surge(step)} m surge), {name}: libcosim {a!r}, fmpy {b!r}"
            )

    # The ramp moves the platform towards line 1's anchor (+x): line 1 slackens step by step,
    # and the surge load restores the platform (-x) more and more.
    h1 = [row[OUTPUTS.index("line[1].H")] for row in libcosim_rows]
    fx = [row[OUTPUTS.index("platform.Fx")] for row in libcosim_rows]
    assert all(a > b for a, b in zip([MAP_H] + h1, h1)), h1
    assert all(a > b for a, b in zip([0.0] + fx, fx)), fx
    # At 10 m surge (the last step) line 1's H is the value msqs's own solver gives there
    # (fmu-build/tests/load_with_fmi_crate.rs checks the FMU against it to 1e-12).
    assert close(h1[-1], 523_648.149_880_638, 1e-9), h1[-1]
