<?xml version="1.0" encoding="UTF-8"?>
<!--
  Re-tension between primitives (the paper's failure mode C: a cable that went
  slack between one primitive and the next). The assembled task runs it before
  every primitive that starts from the previous one's hand-off: if the pad does not
  feel the held span taut, grip firmly and pull away from the fixture the span comes
  from until the tension is back (a bounded pull). It never fails the task by itself:
  a hand-off it cannot re-tension (no cable in the fingers, a pull that meets
  nothing) is left to the next primitive, whose own checks report it.
-->
<root BTCPP_format="4">
  <BehaviorTree ID="retension">
    <Fallback name="re-tension">
      <TensionAbove name="still taut" threshold_n="{taut_tension_n}"/>
      <ForceSuccess name="or take up the slack">
        <Sequence name="take up the slack">
          <CloseUntilGripForce name="grip" force_n="{grip_force_n}"/>
          <PlanRetension prev_fixture="{prev_fixture}" away="{away}"/>
          <ReactiveFallback name="pull until taut">
            <TensionAbove name="taut again" threshold_n="{tension_n}"/>
            <MoveLine name="pull away from the fixture" direction="{away}" distance_m="{pull_max_m}" speed_m_per_s="{pull_speed_m_per_s}"/>
          </ReactiveFallback>
        </Sequence>
      </ForceSuccess>
    </Fallback>
  </BehaviorTree>

  <TreeNodesModel>
    <Action ID="CloseUntilGripForce">
      <MetadataFields><Metadata description="Closes the gripper slowly until the tactile grip force exceeds a threshold, then holds."/></MetadataFields>
      <input_port name="force_n" type="double" default="1.5">Tactile grip force to exceed, N.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.01">Finger speed, m/s (capped at the gripper&apos;s limit).</input_port>
      <input_port name="grasp_force_n" type="double" default="5.0">Force limit of the gripper&apos;s grasp, N (5 to 80).</input_port>
      <input_port name="settle_s" type="double" default="0.2">How long to wait for the tactile force once the gripper holds, s.</input_port>
    </Action>
    <Action ID="MoveLine">
      <MetadataFields><Metadata description="Moves the TCP along a straight line from where it is, optionally wiggling sideways."/></MetadataFields>
      <input_port name="direction" type="Vector3">Direction of travel in B (normalised).</input_port>
      <input_port name="distance_m" type="double">Length of the line, m.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.02">Linear TCP speed, m/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="wiggle_axis" type="Vector3" default="0;0;0">Sideways wiggle direction in B (zero: no wiggle).</input_port>
      <input_port name="wiggle_amplitude_m" type="double" default="0">Wiggle amplitude, m.</input_port>
      <input_port name="wiggle_frequency_hz" type="double" default="2">Wiggle frequency, Hz (lowered to keep under the speed limit).</input_port>
      <input_port name="tolerance_m" type="double" default="0.001">How close the measured TCP must come to the end of the path, m.</input_port>
      <input_port name="settle_timeout_s" type="double" default="1.0">How long to wait at the end for the TCP to arrive before failing, s.</input_port>
    </Action>
    <Action ID="PlanRetension">
      <MetadataFields><Metadata description="Plans a re-tension: the direction in the plane from the fixture the held span comes from to the TCP."/></MetadataFields>
      <input_port name="prev_fixture" type="Pose2D">The fixture the held span comes from, in B.</input_port>
      <output_port name="away" type="Vector3">Unit direction from that fixture to the TCP in the plane, in B.</output_port>
    </Action>
    <Condition ID="TensionAbove">
      <MetadataFields><Metadata description="Succeeds while the shear along the cable (its tension, or a push along it) exceeds a threshold."/></MetadataFields>
      <input_port name="threshold_n" type="double" default="0.8">Tension above the tare, N.</input_port>
      <input_port name="offset_n" type="double" default="0">Tare subtracted first (from ReadTension), N.</input_port>
    </Condition>
    <SubTree ID="retension">
      <MetadataFields><Metadata description="Re-tension at a hand-off: if the held span is not felt taut, grip and pull away from the fixture it comes from until it is (bounded); never fails the task."/></MetadataFields>
      <input_port name="prev_fixture" type="Pose2D">The fixture the held span comes from (the one the previous primitive handled), in B.</input_port>
      <input_port name="taut_tension_n" type="double" default="0.5">Tension at which the held span counts as still taut, N.</input_port>
      <input_port name="grip_force_n" type="double" default="2.0">Tactile grip force for the pull, N.</input_port>
      <input_port name="tension_n" type="double" default="1.0">Tension that ends the pull, N.</input_port>
      <input_port name="pull_max_m" type="double" default="0.01">Longest pull, m.</input_port>
      <input_port name="pull_speed_m_per_s" type="double" default="0.005">Pull speed, m/s.</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
