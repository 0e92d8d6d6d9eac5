<?xml version="1.0" encoding="UTF-8"?>
<!--
  Connector insertion (paper, Method, "Connector insertion"): follow the cable and grasp
  it near the connector; move above the socket and down until GelSight shows a force
  along the cable (the plug touched the housing); then, in hybrid force-position control,
  rotate about the normal keeping the normal force until the force along the cable drops
  suddenly with a strong torque (the plug fell into the receptacle); then push down. If an
  attempt fails, retreat and start again from a point re-sampled near the socket; the
  sampler's seed comes from the blackboard, so a run repeats exactly.
-->
<root BTCPP_format="4">
  <BehaviorTree ID="insert">
    <Sequence name="insert">
      <PlanInsert fixture="{fixture}" pregrasp="{pregrasp}" above="{above}" descend_m="{descend_m}"/>
      <SubTree ID="follow_to" name="follow to the connector" target="{pregrasp}" _autoremap="true"/>
      <CloseUntilGripForce name="grasp near the connector" force_n="{grip_force_n}"/>
      <MoveToPose name="above the socket" target="{above}"/>
      <RetryUntilSuccessful name="attempts, re-sampling the start" num_attempts="{max_attempts}">
        <Sequence name="attempt">
          <SampleNearPoint name="start point" center="{above}" radius_m="{resample_radius_m}" seed="{seed}" sample="{attempt_start}"/>
          <MoveToPose name="to the start point" target="{attempt_start}"/>
          <Fallback name="insert or retreat">
            <Sequence name="explore and push">
              <ReactiveFallback name="down until contact">
                <TensionAbove name="force along the cable" threshold_n="{contact_force_n}"/>
                <ForceFailure>
                  <MoveLine name="down" direction="0;0;-1" distance_m="{descend_m}" speed_m_per_s="0.01"/>
                </ForceFailure>
              </ReactiveFallback>
              <ReactiveFallback name="rotary exploration">
                <Sequence name="fell in">
                  <ForceDrop name="sudden force drop" rate_n_per_s="{drop_rate_n_per_s}"/>
                  <TorqueSpike name="strong torque" sign="any" threshold_nm="{fell_in_torque_nm}"/>
                </Sequence>
                <ForceFailure>
                  <HybridForceMotion name="rotate keeping the normal force" force_n="{press_force_n}" duration_s="{explore_s}"/>
                </ForceFailure>
              </ReactiveFallback>
              <Timeout name="push limit" msec="3000">
                <MoveLine name="push down" direction="0;0;-1" distance_m="{push_m}" speed_m_per_s="0.005"/>
              </Timeout>
            </Sequence>
            <ForceFailure>
              <MoveLine name="retreat" direction="0;0;1" distance_m="{retreat_m}" speed_m_per_s="0.02"/>
            </ForceFailure>
          </Fallback>
        </Sequence>
      </RetryUntilSuccessful>
      <OpenUntilGripForce name="release the plug" force_n="{release_force_n}"/>
      <ReadTcpPose name="hand-off" pose="{end_pose}"/>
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
    <Condition ID="ForceDrop">
      <MetadataFields><Metadata description="Succeeds while the force along the cable is falling faster than a rate (a sudden drop)."/></MetadataFields>
      <input_port name="rate_n_per_s" type="double" default="5.0">Rate of fall, N/s.</input_port>
    </Condition>
    <Action ID="HybridForceMotion">
      <MetadataFields><Metadata description="Presses down along B&apos;s z with a force while the other axes spiral about the start and the tool yaws back and forth."/></MetadataFields>
      <input_port name="force_n" type="double" default="2.0">Force the tool exerts downward, N.</input_port>
      <input_port name="circle_radius_m" type="double" default="0.002">Radius the spiral grows to in its first period, m.</input_port>
      <input_port name="yaw_amplitude_rad" type="double" default="0.3">Amplitude of the yaw swing about the vertical, rad.</input_port>
      <input_port name="period_s" type="double" default="2.0">Period of spiral and swing, s (lengthened to keep under the speed limits).</input_port>
      <input_port name="duration_s" type="double" default="6.0">How long to explore before succeeding, s.</input_port>
      <input_port name="compliant_speed_m_per_s" type="double" default="0.01">Speed limit along the compliant axis, m/s.</input_port>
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
    </Action>
    <Action ID="PlanInsert">
      <MetadataFields><Metadata description="Plans the insertion primitive: the grasp near the connector and the pose above the socket."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The socket, in B.</input_port>
      <input_port name="approach_m" type="double" default="0.05">Where to grasp the cable, before the socket along its -x, m.</input_port>
      <input_port name="grasp_height_m" type="double" default="0.006">TCP height at the grasp, m.</input_port>
      <input_port name="hover_height_m" type="double" default="0.06">TCP height above the socket before descending, m.</input_port>
      <output_port name="pregrasp" type="Pose3">TCP pose at the grasp near the connector.</output_port>
      <output_port name="above" type="Pose3">TCP pose above the socket.</output_port>
      <output_port name="descend_m" type="double">Longest descent looking for contact, m.</output_port>
    </Action>
    <Action ID="ReadTcpPose">
      <MetadataFields><Metadata description="Writes the measured TCP pose, in B, to a blackboard entry."/></MetadataFields>
      <output_port name="pose" type="Pose3">The measured TCP pose in B.</output_port>
    </Action>
    <Action ID="SampleNearPoint">
      <MetadataFields><Metadata description="Draws a start point near a centre (the centre first), seeded from the blackboard so a run repeats exactly."/></MetadataFields>
      <input_port name="center" type="Pose3">The nominal start pose, in B.</input_port>
      <input_port name="radius_m" type="double" default="0.003">Radius of the disc samples are drawn from, m.</input_port>
      <input_port name="seed" type="int" default="0">Seed for the generator (read on the first draw).</input_port>
      <input_port name="first_exact" type="bool" default="true">Whether the first draw is the centre itself.</input_port>
      <output_port name="sample" type="Pose3">The drawn pose, in B.</output_port>
    </Action>
    <Condition ID="TensionAbove">
      <MetadataFields><Metadata description="Succeeds while the shear along the cable (its tension, or a push along it) exceeds a threshold."/></MetadataFields>
      <input_port name="threshold_n" type="double" default="0.8">Tension above the tare, N.</input_port>
      <input_port name="offset_n" type="double" default="0">Tare subtracted first (from ReadTension), N.</input_port>
    </Condition>
    <Condition ID="TorqueSpike">
      <MetadataFields><Metadata description="Succeeds while the in-plane torque of the given sign, or its rate, exceeds a threshold."/></MetadataFields>
      <input_port name="threshold_nm" type="double" default="0.004">Torque, N m.</input_port>
      <input_port name="rate_threshold_nm_per_s" type="double" default="inf">Torque rate, N m/s (inf: ignore the rate).</input_port>
      <input_port name="sign" type="std::string" default="any">ccw (positive on screen), cw, or any.</input_port>
    </Condition>
    <SubTree ID="insert">
      <MetadataFields><Metadata description="Insertion: grasp near the connector, down until contact, rotary exploration under force control until the plug falls in, push; on failure retreat and re-sample the start near the socket."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The socket's pose in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture's pose in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture's pose in B (the socket itself).</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the previous primitive ended, in B.</input_port>
      <output_port name="end_pose" type="Pose3">TCP pose where this primitive ends, in B.</output_port>
      <input_port name="seed" type="int" default="0">Seed for re-sampling the start point.</input_port>
      <input_port name="grip_force_n" type="double" default="2.0">Tactile grip force for a firm hold, N.</input_port>
      <input_port name="release_force_n" type="double" default="0.3">Tactile grip force that ends loosening, N.</input_port>
      <input_port name="tension_n" type="double" default="0.8">Tension that ends a pull while following, N.</input_port>
      <input_port name="step_m" type="double" default="0.03">Longest slide a cycle while following, m.</input_port>
      <input_port name="max_cycles" type="int" default="20">Regrasp cycles before giving up following.</input_port>
      <input_port name="max_attempts" type="int" default="4">Insertion attempts before giving up.</input_port>
      <input_port name="resample_radius_m" type="double" default="0.003">Radius the start point is re-sampled in, m.</input_port>
      <input_port name="contact_force_n" type="double" default="0.5">Force along the cable that shows contact with the housing, N.</input_port>
      <input_port name="press_force_n" type="double" default="2.0">Downward force kept during the exploration, N.</input_port>
      <input_port name="explore_s" type="double" default="6.0">Longest exploration, s.</input_port>
      <input_port name="drop_rate_n_per_s" type="double" default="5.0">Rate of fall of the force along the cable that shows the plug fell in, N/s.</input_port>
      <input_port name="fell_in_torque_nm" type="double" default="0.004">Torque that shows the plug is caught in the receptacle, N m.</input_port>
      <input_port name="push_m" type="double" default="0.008">Final push, m.</input_port>
      <input_port name="retreat_m" type="double" default="0.01">Retreat after a failed attempt, m.</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
