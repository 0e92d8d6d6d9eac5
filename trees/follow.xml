<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cable following (paper, Method, "Cable following"): a loop of
    i)   close slowly until the tactile grip force exceeds a threshold,
    ii)  pull toward the target until the shear along the cable (tension) exceeds a threshold,
    iii) open slowly until the grip force falls below a threshold,
    iv)  slide along the cable toward the target, keeping it centred on the pad,
  until the grasp point reaches the target. "follow_to" is the loop; "follow" is the
  primitive for a START fixture: grasp the cable at the clamp's exit, then follow it out
  toward the next fixture. First version: thresholds and speeds are ports with defaults,
  to be tuned against the simulator.
-->
<root BTCPP_format="4">
  <BehaviorTree ID="follow">
    <Sequence name="follow">
      <PlanFollow fixture="{fixture}" next_fixture="{next_fixture}" grasp_above="{grasp_above}" grasp="{grasp}" target="{target}"/>
      <GripperMoveTo name="open" width_m="{open_width_m}"/>
      <MoveToPose name="above the grasp" target="{grasp_above}" speed_m_per_s="0.05"/>
      <MoveToPose name="down to the grasp" target="{grasp}" speed_m_per_s="0.01"/>
      <SubTree ID="follow_to" name="follow the cable out" target="{target}" grip_force_n="{grip_force_n}" release_force_n="{release_force_n}" tension_n="{tension_n}" step_m="{step_m}" max_cycles="{max_cycles}"/>
      <ReadTcpPose name="hand-off" pose="{end_pose}"/>
    </Sequence>
  </BehaviorTree>

  <BehaviorTree ID="follow_to">
    <RetryUntilSuccessful name="regrasp cycles" num_attempts="{max_cycles}">
      <Sequence name="cycle">
        <CloseUntilGripForce name="grip" force_n="{grip_force_n}"/>
        <ReactiveFallback name="pull until taut">
          <TensionAbove name="taut" threshold_n="{tension_n}"/>
          <MoveToPose name="pull toward the target" target="{target}" speed_m_per_s="{pull_speed_m_per_s}"/>
        </ReactiveFallback>
        <Fallback name="arrived or slide">
          <TcpNear name="arrived" target="{target}" tolerance_m="0.003"/>
          <Sequence name="slide">
            <OpenUntilGripForce name="loosen" force_n="{release_force_n}"/>
            <ReactiveSequence name="slide keeping contact">
              <Inverter>
                <ContactLost name="cable slipped out"/>
              </Inverter>
              <SlideAlongCable name="slide along the cable" target="{target}" step_m="{step_m}"/>
            </ReactiveSequence>
            <TcpNear name="arrived after the slide" target="{target}" tolerance_m="0.003"/>
          </Sequence>
        </Fallback>
      </Sequence>
    </RetryUntilSuccessful>
  </BehaviorTree>

  <TreeNodesModel>
    <Action ID="CloseUntilGripForce">
      <MetadataFields><Metadata description="Closes the gripper slowly until the tactile grip force exceeds a threshold, then holds."/></MetadataFields>
      <input_port name="force_n" type="double" default="1.5">Tactile grip force to exceed, N.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.01">Finger speed, m/s (capped at the gripper&apos;s limit).</input_port>
      <input_port name="grasp_force_n" type="double" default="5.0">Force limit of the gripper&apos;s grasp, N (5 to 80).</input_port>
      <input_port name="settle_s" type="double" default="0.2">How long to wait for the tactile force once the gripper holds, s.</input_port>
    </Action>
    <Condition ID="ContactLost">
      <MetadataFields><Metadata description="Succeeds when nothing touches the pad (or the contact is smaller than an area)."/></MetadataFields>
      <input_port name="min_area_m2" type="double" default="0">Smallest contact area that still counts, m^2.</input_port>
    </Condition>
    <Action ID="GripperMoveTo">
      <MetadataFields><Metadata description="Moves the fingers to a width."/></MetadataFields>
      <input_port name="width_m" type="double">Opening between the fingers, m.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.05">Finger speed, m/s (capped at the gripper&apos;s limit).</input_port>
    </Action>
    <Action ID="MoveToPose">
      <MetadataFields><Metadata description="Moves the TCP in a straight line to a pose, turning it on the way."/></MetadataFields>
      <input_port name="target" type="Pose3">TCP pose to reach, in B.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.03">Linear TCP speed, m/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="angular_speed_rad_per_s" type="double" default="0.3">Angular TCP speed, rad/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="tolerance_m" type="double" default="0.001">How close the measured TCP must come to the end of the path, m.</input_port>
      <input_port name="settle_timeout_s" type="double" default="1.0">How long to wait at the end for the TCP to arrive before failing, s.</input_port>
    </Action>
    <Action ID="OpenUntilGripForce">
      <MetadataFields><Metadata description="Opens the gripper slowly until the tactile grip force falls below a threshold, then stops."/></MetadataFields>
      <input_port name="force_n" type="double" default="0.3">Tactile grip force to fall below, N.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.005">Finger speed, m/s (capped at the gripper&apos;s limit).</input_port>
      <input_port name="max_width_m" type="double" default="0.03">Width at which to give up opening, m.</input_port>
    </Action>
    <Action ID="PlanFollow">
      <MetadataFields><Metadata description="Plans the follow primitive: the grasp at the fixture&apos;s exit and the target toward the next fixture."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The fixture the cable leaves, in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture on the route, in B.</input_port>
      <input_port name="grasp_offset_m" type="double" default="0.04">Grasp point&apos;s distance from the fixture centre along its +x, m.</input_port>
      <input_port name="grasp_height_m" type="double" default="0.006">TCP height at the grasp, m.</input_port>
      <input_port name="approach_height_m" type="double" default="0.05">TCP height above the grasp point before descending, m.</input_port>
      <input_port name="follow_height_m" type="double" default="0.02">TCP height at the end of the follow, m.</input_port>
      <input_port name="follow_distance_m" type="double" default="0.08">How far to follow toward the next fixture, m.</input_port>
      <output_port name="grasp_above" type="Pose3">TCP pose above the grasp point.</output_port>
      <output_port name="grasp" type="Pose3">TCP pose at the grasp point.</output_port>
      <output_port name="target" type="Pose3">TCP pose where the follow ends.</output_port>
    </Action>
    <Action ID="ReadTcpPose">
      <MetadataFields><Metadata description="Writes the measured TCP pose, in B, to a blackboard entry."/></MetadataFields>
      <output_port name="pose" type="Pose3">The measured TCP pose in B.</output_port>
    </Action>
    <Action ID="SlideAlongCable">
      <MetadataFields><Metadata description="Slides the fingers along the cable toward a target by at most one step, keeping the cable centred on the pad."/></MetadataFields>
      <input_port name="target" type="Pose3">Where the grasp point should end up, in B.</input_port>
      <input_port name="step_m" type="double" default="0.03">Longest slide this activation, m.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.02">Linear TCP speed, m/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="centring_gain_per_s" type="double" default="2.0">Tool-z velocity per metre of contact offset, 1/s.</input_port>
      <input_port name="max_correction_m" type="double" default="0.004">Largest centring correction along the tool&apos;s z, m.</input_port>
    </Action>
    <Condition ID="TcpNear">
      <MetadataFields><Metadata description="Succeeds when the measured TCP is within a distance of a target position."/></MetadataFields>
      <input_port name="target" type="Pose3">Target pose in B (position compared).</input_port>
      <input_port name="tolerance_m" type="double" default="0.003">Distance, m.</input_port>
    </Condition>
    <Condition ID="TensionAbove">
      <MetadataFields><Metadata description="Succeeds while the shear along the cable (its tension, or a push along it) exceeds a threshold."/></MetadataFields>
      <input_port name="threshold_n" type="double" default="0.8">Tension, N.</input_port>
    </Condition>
    <SubTree ID="follow">
      <MetadataFields><Metadata description="Cable following from a START fixture: grasp at the clamp's exit and follow the cable out toward the next fixture."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The fixture's pose in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture's pose in B (the fixture itself for the first entry).</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture's pose in B.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the previous primitive ended, in B.</input_port>
      <output_port name="end_pose" type="Pose3">TCP pose where this primitive ends, in B.</output_port>
      <input_port name="open_width_m" type="double" default="0.02">Finger opening before the grasp, m.</input_port>
      <input_port name="grip_force_n" type="double" default="1.5">Tactile grip force that ends closing, N.</input_port>
      <input_port name="release_force_n" type="double" default="0.3">Tactile grip force that ends loosening, N.</input_port>
      <input_port name="tension_n" type="double" default="0.8">Tension that ends a pull, N.</input_port>
      <input_port name="step_m" type="double" default="0.03">Longest slide a cycle, m.</input_port>
      <input_port name="max_cycles" type="int" default="20">Regrasp cycles before giving up.</input_port>
    </SubTree>
    <SubTree ID="follow_to">
      <MetadataFields><Metadata description="The following loop: grip, pull until taut, loosen, slide keeping the cable centred, until the TCP reaches the target."/></MetadataFields>
      <input_port name="target" type="Pose3">Where the grasp point should end up, in B.</input_port>
      <input_port name="grip_force_n" type="double" default="1.5">Tactile grip force that ends closing, N.</input_port>
      <input_port name="release_force_n" type="double" default="0.3">Tactile grip force that ends loosening, N.</input_port>
      <input_port name="tension_n" type="double" default="0.8">Tension that ends a pull, N.</input_port>
      <input_port name="step_m" type="double" default="0.03">Longest slide a cycle, m.</input_port>
      <input_port name="pull_speed_m_per_s" type="double" default="0.02">Pull speed, m/s.</input_port>
      <input_port name="max_cycles" type="int" default="20">Regrasp cycles before giving up.</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
