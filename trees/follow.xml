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
      <PlanFollow fixture="{fixture}" next_fixture="{next_fixture}" grasp_offset_m="{grasp_offset_m}" least_reach_m="{least_reach_m}" grasp_above="{grasp_above}" grasp="{grasp}" target="{target}"/>
      <GripperMoveTo name="open" width_m="{open_width_m}"/>
      <MoveToPose name="above the grasp" target="{grasp_above}" speed_m_per_s="0.08"/>
      <MoveToPose name="down to the grasp" target="{grasp}" speed_m_per_s="0.02"/>
      <SubTree ID="follow_to" name="follow the cable out" target="{target}" _autoremap="true"/>
      <ReadTcpPose name="hand-off" pose="{end_pose}"/>
    </Sequence>
  </BehaviorTree>

  <BehaviorTree ID="follow_to">
    <Sequence name="follow to">
      <PlanSlides name="plan the slides" target="{target}" step_m="{step_m}" cycles="{slides}" toward="{toward}" back="{back}"/>
      <Repeat name="slides" num_cycles="{slides}">
        <Sequence name="cycle">
          <RetryUntilSuccessful name="grasp, or back up and re-acquire" num_attempts="{max_regrasps}">
            <Fallback name="grasp or back up">
              <CloseUntilGripForce name="grip" force_n="{grip_force_n}"/>
              <ForceFailure>
                <Sequence name="re-acquire">
                  <GripperMoveTo name="reopen" width_m="{open_width_m}"/>
                  <MoveLine name="back up along the path" direction="{back}" distance_m="{backup_m}" speed_m_per_s="0.02"/>
                </Sequence>
              </ForceFailure>
            </Fallback>
          </RetryUntilSuccessful>
          <ReadToolHeading name="the cable's heading" direction="{heading}"/>
          <ReactiveFallback name="pull until taut">
            <TensionAbove name="taut" threshold_n="{tension_n}"/>
            <MoveLine name="pull along the cable" direction="{heading}" distance_m="{pull_max_m}" speed_m_per_s="{pull_speed_m_per_s}"/>
          </ReactiveFallback>
          <OpenUntilGripForce name="loosen" force_n="{release_force_n}" max_width_m="{slide_width_m}"/>
          <SlideAlongCable name="slide along the felt cable" target="{target}" step_m="{step_m}" speed_m_per_s="{slide_speed_m_per_s}" max_correction_m="0" steer_gain_rad_per_s_per_m="{steer_gain_rad_per_s_per_m}"/>
        </Sequence>
      </Repeat>
      <CloseUntilGripForce name="hold" force_n="{grip_force_n}"/>
      <MoveToPose name="draw the cable to the target" target="{target}" speed_m_per_s="{pull_speed_m_per_s}"/>
    </Sequence>
  </BehaviorTree>

  <TreeNodesModel>
    <Action ID="CloseUntilGripForce">
      <MetadataFields><Metadata description="Closes the gripper slowly until the tactile grip force exceeds a threshold, then holds."/></MetadataFields>
      <input_port name="force_n" type="double" default="1.5">Tactile grip force to exceed, N.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.01">Finger speed, m/s (capped at the gripper&apos;s limit).</input_port>
      <input_port name="grasp_force_n" type="double" default="5.0">Force limit of the gripper&apos;s grasp, N (5 to 80).</input_port>
      <input_port name="settle_s" type="double" default="0.2">How long to wait for the tactile force once the gripper holds, s.</input_port>
    </Action>
    <Action ID="GripperMoveTo">
      <MetadataFields><Metadata description="Moves the fingers to a width."/></MetadataFields>
      <input_port name="width_m" type="double">Opening between the fingers, m.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.05">Finger speed, m/s (capped at the gripper&apos;s limit).</input_port>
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
      <input_port name="step_m" type="double" default="0">Opening a step, m (0: open continuously).</input_port>
      <input_port name="settle_s" type="double" default="0.1">Wait after each step for the tactile reading, s.</input_port>
      <input_port name="beyond_m" type="double" default="0">Further opening once the grip is let go, m (a loose cage round the cable).</input_port>
    </Action>
    <Action ID="PlanFollow">
      <MetadataFields><Metadata description="Plans the follow primitive: the grasp at the fixture&apos;s exit and the target toward the next fixture."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The fixture the cable leaves, in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture on the route, in B.</input_port>
      <input_port name="grasp_offset_m" type="double" default="0.04">Grasp point&apos;s distance from the fixture centre along its +x, m.</input_port>
      <input_port name="grasp_height_m" type="double" default="0.0003">TCP height at the grasp, m.</input_port>
      <input_port name="approach_height_m" type="double" default="0.05">TCP height above the grasp point before descending, m.</input_port>
      <input_port name="follow_height_m" type="double" default="0.0003">TCP height at the end of the follow, m.</input_port>
      <input_port name="follow_distance_m" type="double" default="0.5">Longest follow toward the next fixture, m.</input_port>
      <input_port name="standoff_m" type="double" default="0.05">How far short of the next fixture&apos;s centre the follow ends (its hand-off), m.</input_port>
      <input_port name="least_reach_m" type="double" default="0">Least follow from the grasp, whatever the standoff, m (room for the next primitive&apos;s swing about the clamp&apos;s exit).</input_port>
      <output_port name="grasp_above" type="Pose3">TCP pose above the grasp point.</output_port>
      <output_port name="grasp" type="Pose3">TCP pose at the grasp point.</output_port>
      <output_port name="target" type="Pose3">TCP pose where the follow ends.</output_port>
    </Action>
    <Action ID="PlanSlides">
      <MetadataFields><Metadata description="Plans a follow&apos;s slides: how many steps of cable lie between the TCP and a target, in the plane."/></MetadataFields>
      <input_port name="target" type="Pose3">Where the grasp point should end up, in B.</input_port>
      <input_port name="step_m" type="double" default="0.03">Length of one slide, m.</input_port>
      <output_port name="cycles" type="int">Slides to make.</output_port>
      <output_port name="toward" type="Vector3">Unit direction from the TCP to the target in the plane, in B.</output_port>
      <output_port name="back" type="Vector3">The opposite direction (back along the path), in B.</output_port>
    </Action>
    <Action ID="ReadTcpPose">
      <MetadataFields><Metadata description="Writes the measured TCP pose, in B, to a blackboard entry."/></MetadataFields>
      <output_port name="pose" type="Pose3">The measured TCP pose in B.</output_port>
    </Action>
    <Action ID="ReadToolHeading">
      <MetadataFields><Metadata description="Writes the measured tool x axis (where a held cable runs), in the board plane, to a blackboard entry."/></MetadataFields>
      <output_port name="direction" type="Vector3">Unit direction of T&apos;s x levelled into B&apos;s plane.</output_port>
    </Action>
    <Action ID="SlideAlongCable">
      <MetadataFields><Metadata description="Slides the fingers along the cable by one step: toward a target, or (with a steering gain) along the tool&apos;s x turned by the felt cable, keeping it centred on the pad."/></MetadataFields>
      <input_port name="target" type="Pose3">Where the grasp point should end up, in B.</input_port>
      <input_port name="step_m" type="double" default="0.03">Longest slide this activation, m.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.02">Linear TCP speed, m/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="centring_gain_per_s" type="double" default="2.0">Tool-z velocity per metre of contact offset, 1/s.</input_port>
      <input_port name="max_correction_m" type="double" default="0.004">Largest centring correction along the tool&apos;s z, m.</input_port>
      <input_port name="steer_gain_rad_per_s_per_m" type="double" default="0">Yaw rate per metre of contact-centre offset along the pad&apos;s x, rad/s/m (0: slide straight to the target).</input_port>
    </Action>
    <Condition ID="TensionAbove">
      <MetadataFields><Metadata description="Succeeds while the shear along the cable (its tension, or a push along it) exceeds a threshold."/></MetadataFields>
      <input_port name="threshold_n" type="double" default="0.8">Tension above the tare, N.</input_port>
      <input_port name="offset_n" type="double" default="0">Tare subtracted first (from ReadTension), N.</input_port>
    </Condition>
    <SubTree ID="follow">
      <MetadataFields><Metadata description="Cable following from a START fixture: grasp at the clamp's exit and follow the cable out toward the next fixture."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The fixture's pose in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture's pose in B (the fixture itself for the first entry).</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture's pose in B.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the previous primitive ended, in B.</input_port>
      <output_port name="end_pose" type="Pose3">TCP pose where this primitive ends, in B.</output_port>
      <input_port name="grasp_offset_m" type="double" default="0.04">First grasp's distance from the clamp's centre along its +x, m.</input_port>
      <input_port name="least_reach_m" type="double" default="0">Least follow from the first grasp, m (room for the next primitive's swing about the clamp's exit).</input_port>
      <input_port name="open_width_m" type="double" default="0.016">Finger opening to grasp or re-acquire the cable, m.</input_port>
      <input_port name="grip_force_n" type="double" default="1.5">Tactile grip force that ends closing, N.</input_port>
      <input_port name="release_force_n" type="double" default="0.3">Tactile grip force that ends loosening, N.</input_port>
      <input_port name="slide_width_m" type="double" default="0.005">Widest opening while sliding (the cable stays between the fingers), m.</input_port>
      <input_port name="tension_n" type="double" default="1.0">Tension that ends a pull, N.</input_port>
      <input_port name="pull_max_m" type="double" default="0.01">Longest pull a cycle, m.</input_port>
      <input_port name="pull_speed_m_per_s" type="double" default="0.005">Pull speed, m/s.</input_port>
      <input_port name="step_m" type="double" default="0.02">Length of one slide, m.</input_port>
      <input_port name="steer_gain_rad_per_s_per_m" type="double" default="0">Yaw rate per metre of contact-centre offset while sliding, rad/s/m.</input_port>
      <input_port name="slide_speed_m_per_s" type="double" default="0.006">Slide speed, m/s.</input_port>
      <input_port name="backup_m" type="double" default="0.01">How far to back up before re-acquiring the cable, m.</input_port>
      <input_port name="max_regrasps" type="int" default="3">Grasp attempts a cycle before giving up.</input_port>
    </SubTree>
    <SubTree ID="follow_to">
      <MetadataFields><Metadata description="The following loop: grip, pull until taut, loosen, slide keeping the cable centred, until the TCP reaches the target."/></MetadataFields>
      <input_port name="target" type="Pose3">Where the grasp point should end up, in B.</input_port>
      <input_port name="open_width_m" type="double" default="0.016">Finger opening to grasp or re-acquire the cable, m.</input_port>
      <input_port name="grip_force_n" type="double" default="1.5">Tactile grip force that ends closing, N.</input_port>
      <input_port name="release_force_n" type="double" default="0.3">Tactile grip force that ends loosening, N.</input_port>
      <input_port name="slide_width_m" type="double" default="0.005">Widest opening while sliding (the cable stays between the fingers), m.</input_port>
      <input_port name="tension_n" type="double" default="1.0">Tension that ends a pull, N.</input_port>
      <input_port name="pull_max_m" type="double" default="0.01">Longest pull a cycle, m.</input_port>
      <input_port name="pull_speed_m_per_s" type="double" default="0.005">Pull speed, m/s.</input_port>
      <input_port name="step_m" type="double" default="0.02">Length of one slide, m.</input_port>
      <input_port name="steer_gain_rad_per_s_per_m" type="double" default="0">Yaw rate per metre of contact-centre offset while sliding, rad/s/m.</input_port>
      <input_port name="slide_speed_m_per_s" type="double" default="0.006">Slide speed, m/s.</input_port>
      <input_port name="backup_m" type="double" default="0.01">How far to back up before re-acquiring the cable, m.</input_port>
      <input_port name="max_regrasps" type="int" default="3">Grasp attempts a cycle before giving up.</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
