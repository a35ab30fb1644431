<?xml version="1.0" encoding="utf-8"?>
<!-- OC3-Hywind in OSP libcosim: the platform FMU (OC3HywindPlatform.py, built with PythonFMU) and
     the msqs mooring FMU (built with pose inputs). Sources are relative to this file: both FMUs are built into
     target/coupled/ by libcosim_master.py, which loads a copy of this file with the step size, the
     initial values and the deck of a run filled in. The pose goes from the platform to the mooring,
     the load (moments about the displaced reference point) and K_body back. -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>0.1</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="platform" source="../../target/coupled/OC3HywindPlatform.fmu">
      <InitialValues>
        <InitialValue variable="coupling"><Integer value="1"/></InitialValue>
        <InitialValue variable="loads_lag"><Integer value="1"/></InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="mooring" source="../../target/coupled/OC3Hywind_pose.fmu">
      <InitialValues>
        <InitialValue variable="solver.on_failure"><Integer value="2"/></InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections>
    <VariableConnection>
      <Variable simulator="platform" name="x"/>
      <Variable simulator="mooring" name="platform.x"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="platform" name="y"/>
      <Variable simulator="mooring" name="platform.y"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="platform" name="z"/>
      <Variable simulator="mooring" name="platform.z"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="platform" name="roll"/>
      <Variable simulator="mooring" name="platform.roll"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="platform" name="pitch"/>
      <Variable simulator="mooring" name="platform.pitch"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="platform" name="yaw"/>
      <Variable simulator="mooring" name="platform.yaw"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="platform.Fx"/>
      <Variable simulator="platform" name="Fx"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="platform.Fy"/>
      <Variable simulator="platform" name="Fy"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="platform.Fz"/>
      <Variable simulator="platform" name="Fz"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="platform.Mx"/>
      <Variable simulator="platform" name="Mx"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="platform.My"/>
      <Variable simulator="platform" name="My"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="platform.Mz"/>
      <Variable simulator="platform" name="Mz"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[1,1]"/>
      <Variable simulator="platform" name="K[1,1]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[1,2]"/>
      <Variable simulator="platform" name="K[1,2]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[1,3]"/>
      <Variable simulator="platform" name="K[1,3]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[1,4]"/>
      <Variable simulator="platform" name="K[1,4]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[1,5]"/>
      <Variable simulator="platform" name="K[1,5]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[1,6]"/>
      <Variable simulator="platform" name="K[1,6]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[2,1]"/>
      <Variable simulator="platform" name="K[2,1]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[2,2]"/>
      <Variable simulator="platform" name="K[2,2]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[2,3]"/>
      <Variable simulator="platform" name="K[2,3]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[2,4]"/>
      <Variable simulator="platform" name="K[2,4]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[2,5]"/>
      <Variable simulator="platform" name="K[2,5]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[2,6]"/>
      <Variable simulator="platform" name="K[2,6]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[3,1]"/>
      <Variable simulator="platform" name="K[3,1]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[3,2]"/>
      <Variable simulator="platform" name="K[3,2]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[3,3]"/>
      <Variable simulator="platform" name="K[3,3]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[3,4]"/>
      <Variable simulator="platform" name="K[3,4]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[3,5]"/>
      <Variable simulator="platform" name="K[3,5]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[3,6]"/>
      <Variable simulator="platform" name="K[3,6]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[4,1]"/>
      <Variable simulator="platform" name="K[4,1]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[4,2]"/>
      <Variable simulator="platform" name="K[4,2]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[4,3]"/>
      <Variable simulator="platform" name="K[4,3]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[4,4]"/>
      <Variable simulator="platform" name="K[4,4]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[4,5]"/>
      <Variable simulator="platform" name="K[4,5]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[4,6]"/>
      <Variable simulator="platform" name="K[4,6]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[5,1]"/>
      <Variable simulator="platform" name="K[5,1]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[5,2]"/>
      <Variable simulator="platform" name="K[5,2]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[5,3]"/>
      <Variable simulator="platform" name="K[5,3]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[5,4]"/>
      <Variable simulator="platform" name="K[5,4]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[5,5]"/>
      <Variable simulator="platform" name="K[5,5]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[5,6]"/>
      <Variable simulator="platform" name="K[5,6]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[6,1]"/>
      <Variable simulator="platform" name="K[6,1]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[6,2]"/>
      <Variable simulator="platform" name="K[6,2]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[6,3]"/>
      <Variable simulator="platform" name="K[6,3]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[6,4]"/>
      <Variable simulator="platform" name="K[6,4]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[6,5]"/>
      <Variable simulator="platform" name="K[6,5]"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="mooring" name="K[6,6]"/>
      <Variable simulator="platform" name="K[6,6]"/>
    </VariableConnection>
  </Connections>
</OspSystemStructure>
