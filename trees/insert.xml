<?xml version="1.0" encoding="UTF-8"?>
<!--
  Connector insertion (paper, Method, "Connector insertion"). The plug lies on the board at
  the free end of its cable, far beyond the fingers of the hand-off: let go of the cable,
  look for the plug with the overhead camera (registered on the socket's housing) and grasp
  it across the overmould a known distance behind its centre; lift it and turn it to point
  down above the socket. Then attempts from a start point re-sampled near the socket (the
  centre first): down until GelSight feels a force along the plug (the tip touched the
  housing); in hybrid force-position control keep the downward force while the tool spirals
  about the contact until the plug falls in (the force along the cable drops suddenly with a
  strong torque, or the tool sinks); push in and check the depth reached from the contact.
  The plug is keyed: a stop about 1 mm in means it is the wrong way round, so withdraw and
  turn it half a turn about its axis before the next attempt; any other failure retreats.
-->
<root BTCPP_format="4">
  <BehaviorTree ID="insert">
    <Sequence name="insert">
      <PlanInsert fixture="{fixture}" grasp_pitch_rad="{grasp_pitch_rad}" grasp_depth_m="{grasp_depth_m}" hover_m="{hover_m}" descend_margin_m="{descend_margin_m}" straight_in_m="{straight_in_m}" above="{above}" tip_in_tool="{tip_in_tool}" descend_m="{descend_m}" park="{park}" in_depth_m="{in_depth_m}" deep_check_m="{deep_check_m}" deep_m="{deep_m}" key_check_m="{key_check_m}" key_m="{key_m}"/>
      <GripperMoveTo name="let go of the cable" width_m="{open_width_m}"/>
      <MoveLine name="up off the cable" direction="0;0;1" distance_m="{lift_m}" speed_m_per_s="0.03"/>
      <MoveToPose name="clear of the camera" target="{park}" speed_m_per_s="0.08" angular_speed_rad_per_s="0.45"/>
      <LocatePlug name="find the plug" fixture="{fixture}" grasp_pitch_rad="{grasp_pitch_rad}" grasp_depth_m="{grasp_depth_m}" grasp_back_m="{grasp_back_m}" approach_height_m="{lift_m}" grasp="{plug_grasp}" above="{plug_above}"/>
      <MoveToPose name="above the plug" target="{plug_above}" speed_m_per_s="0.08" angular_speed_rad_per_s="0.45"/>
      <MoveToPose name="down to the plug" target="{plug_grasp}" speed_m_per_s="0.02"/>
      <CloseUntilGripForce name="grasp the overmould" force_n="{grip_force_n}" grasp_force_n="{plug_grasp_force_n}"/>
      <MoveLine name="lift the plug" direction="0;0;1" distance_m="{lift_m}" speed_m_per_s="0.03"/>
      <MoveToPose name="plug down above the socket" target="{above}" speed_m_per_s="0.05" angular_speed_rad_per_s="0.45"/>
      <Sequence name="feel the housing's top">
        <ToolOffsetPose name="beside the opening" offset_in_tool="{touch_offset_in_tool}" pose="{touch_start}"/>
        <MoveToPose name="over the top face" target="{touch_start}" speed_m_per_s="0.01"/>
        <MoveLine name="settle over the top" direction="0;0;-1" distance_m="0.004" speed_m_per_s="0.004"/>
        <ReadTension name="tare over the top" tension_n="{tare_n}"/>
        <ReactiveFallback name="down onto the top face">
          <Sequence name="touched the top face">
            <DepthReached name="near the top face" reference="{touch_start}" depth_m="{contact_gate_m}"/>
            <TensionAbove name="force along the plug" threshold_n="{contact_force_n}" offset_n="{tare_n}"/>
          </Sequence>
          <SpiralForceSearch name="down onto the top" force_n="{press_force_n}" max_radius_m="0" compliant_speed_m_per_s="{descend_speed_m_per_s}" duration_s="{descend_s}"/>
        </ReactiveFallback>
        <SpiralForceSearch name="rest on the top face" force_n="{press_force_n}" max_radius_m="0" compliant_speed_m_per_s="{descend_speed_m_per_s}" duration_s="{rest_s}"/>
        <ReadTcpPose name="the tip on the top face" pose="{top_pose}"/>
        <MoveLine name="off the top face" direction="0;0;1" distance_m="{retreat_m}" speed_m_per_s="0.02"/>
      </Sequence>
      <RetryUntilSuccessful name="attempts, re-sampling the start" num_attempts="{max_attempts}">
        <Sequence name="attempt">
          <SampleNearPoint name="start point" center="{above}" radius_m="{resample_radius_m}" seed="{seed}" sample="{attempt_start}"/>
          <MoveToPose name="to the start point" target="{attempt_start}" angular_speed_rad_per_s="0.45"/>
          <Fallback name="insert, turn or retreat">
            <Sequence name="explore and push">
              <MoveLine name="settle on the way down" direction="0;0;-1" distance_m="0.004" speed_m_per_s="0.004"/>
              <ReadTension name="tare" tension_n="{tare_n}"/>
              <ReactiveFallback name="down until contact">
                <DepthReached name="tip into the opening" reference="{top_pose}" depth_m="{in_opening_m}"/>
                <Sequence name="touched the housing">
                  <DepthReached name="near the housing" reference="{attempt_start}" depth_m="{contact_gate_m}"/>
                  <TensionAbove name="force along the cable" threshold_n="{contact_force_n}" offset_n="{tare_n}"/>
                </Sequence>
                <SpiralForceSearch name="down pressing" force_n="{press_force_n}" max_radius_m="0" compliant_speed_m_per_s="{descend_speed_m_per_s}" duration_s="{descend_s}"/>
              </ReactiveFallback>
              <ReadTcpPose name="contact" pose="{contact_pose}"/>
              <Fallback name="straight in, or explore">
                <DepthReached name="went straight in" reference="{top_pose}" depth_m="{in_opening_m}"/>
                <ReactiveSequence name="explore unless jammed">
                  <Inverter>
                    <ContactForceAbove name="jammed sideways" threshold_n="{jam_force_n}"/>
                  </Inverter>
                  <ReactiveFallback name="rotary exploration">
                    <Sequence name="fell in">
                      <ForceDrop name="sudden force drop" rate_n_per_s="{drop_rate_n_per_s}"/>
                      <TorqueSpike name="strong torque" sign="any" threshold_nm="{fell_in_torque_nm}"/>
                      <DepthReached name="and dipped below the top" reference="{top_pose}" depth_m="{latch_dip_m}"/>
                    </Sequence>
                    <DepthReached name="sank into the opening" reference="{top_pose}" depth_m="{in_opening_m}"/>
                    <ForceFailure>
                      <SpiralForceSearch name="spiral keeping the normal force" force_n="{press_force_n}" pitch_m="{spiral_pitch_m}" max_radius_m="{spiral_radius_m}" speed_m_per_s="{spiral_speed_m_per_s}" duration_s="{explore_s}"/>
                    </ForceFailure>
                  </ReactiveFallback>
                </ReactiveSequence>
                <Sequence name="jammed or not found: ease in">
                  <SpiralForceSearch name="ease into the opening" force_n="{press_force_n}" max_radius_m="0" compliant_speed_m_per_s="{settle_speed_m_per_s}" duration_s="{ease_s}" compliant_xy="true"/>
                  <DepthReached name="jammed in the opening" reference="{top_pose}" depth_m="{in_opening_m}"/>
                </Sequence>
              </Fallback>
              <ReactiveFallback name="push in">
                <DepthReached name="deep enough" reference="{top_pose}" depth_m="{insert_depth_m}"/>
                <SpiralForceSearch name="push" force_n="{push_force_n}" max_radius_m="0" duration_s="{push_s}" compliant_xy="true"/>
              </ReactiveFallback>
              <DepthReached name="in deep enough" reference="{top_pose}" depth_m="{inserted_m}"/>
            </Sequence>
            <ForceFailure>
              <Fallback name="withdraw or retreat">
                <Sequence name="stopped on the key: wrong way round">
                  <DepthReached name="in the opening" reference="{top_pose}" depth_m="{key_stop_depth_m}"/>
                  <Inverter>
                    <DepthReached name="no deeper than the key" reference="{top_pose}" depth_m="{key_max_m}"/>
                  </Inverter>
                  <MoveLine name="withdraw" direction="0;0;1" distance_m="{retreat_m}" speed_m_per_s="0.02"/>
                  <TurnHalfAbout name="turn the plug half a turn" pose="{above}" pivot_in_tool="{tip_in_tool}" turned="{above}"/>
                </Sequence>
                <MoveLine name="retreat" direction="0;0;1" distance_m="{retreat_m}" speed_m_per_s="0.02"/>
              </Fallback>
            </ForceFailure>
          </Fallback>
        </Sequence>
      </RetryUntilSuccessful>
      <SpiralForceSearch name="let the plug settle between the walls" force_n="{settle_force_n}" max_radius_m="0" compliant_speed_m_per_s="{settle_speed_m_per_s}" duration_s="{settle_s}" compliant_xy="true"/>
      <MoveLine name="ease off the push" direction="0;0;1" distance_m="{ease_off_m}" speed_m_per_s="0.002"/>
      <GripperGrasp name="loosen the grip" force_n="{release_grasp_force_n}" speed_m_per_s="0.01"/>
      <GripperMoveTo name="release the plug" width_m="{release_width_m}" speed_m_per_s="0.05"/>
      <PlanEscape name="look for the cable" fixture="{fixture}" retract_m="{escape_retract_m}" side_step_m="{escape_side_step_m}" side_max_m="{escape_side_max_m}" margin_m="{escape_margin_m}" plug_margin_m="{escape_plug_margin_m}" plug_depth_m="{inserted_m}" max_width_m="{escape_max_width_m}" width="{escape_width}" escape="{escape}" aside="{escape_aside}"/>
      <GripperMoveTo name="open for the way out" width_m="{escape_width}" speed_m_per_s="0.05"/>
      <MoveToPose name="back off the plug" target="{escape}" speed_m_per_s="0.02"/>
      <MoveToPose name="out from under the cable" target="{escape_aside}" speed_m_per_s="0.02"/>
      <MoveLine name="up clear" direction="0;0;1" distance_m="{lift_m}" speed_m_per_s="0.02"/>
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
    <Condition ID="ContactForceAbove">
      <MetadataFields><Metadata description="Succeeds while the force the arm&apos;s wrist sensor measures (its magnitude) exceeds a threshold: the tool pressing on something, well before the protective stop."/></MetadataFields>
      <input_port name="threshold_n" type="double" default="10.0">Wrist force, N.</input_port>
    </Condition>
    <Condition ID="DepthReached">
      <MetadataFields><Metadata description="Succeeds while the measured TCP is at least a depth below a reference pose."/></MetadataFields>
      <input_port name="reference" type="Pose3">The reference pose, in B.</input_port>
      <input_port name="depth_m" type="double" default="0.001">Depth below the reference, m.</input_port>
    </Condition>
    <Condition ID="ForceDrop">
      <MetadataFields><Metadata description="Succeeds while the force along the cable is falling faster than a rate (a sudden drop)."/></MetadataFields>
      <input_port name="rate_n_per_s" type="double" default="5.0">Rate of fall, N/s.</input_port>
    </Condition>
    <Action ID="GripperGrasp">
      <MetadataFields><Metadata description="Closes the fingers with a force limit and succeeds when the gripper reports it holds a part (no tactile condition)."/></MetadataFields>
      <input_port name="force_n" type="double" default="5.0">Grasp force, N (clamped to the gripper&apos;s 5 to 80 N).</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.05">Finger speed, m/s (capped at the gripper&apos;s limit).</input_port>
    </Action>
    <Action ID="GripperMoveTo">
      <MetadataFields><Metadata description="Moves the fingers to a width."/></MetadataFields>
      <input_port name="width_m" type="double">Opening between the fingers, m.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.05">Finger speed, m/s (capped at the gripper&apos;s limit).</input_port>
    </Action>
    <Action ID="LocatePlug">
      <MetadataFields><Metadata description="Finds the plug with the overhead camera (registered on the socket&apos;s housing) and plans a grasp across its overmould."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The socket, in B (the cloud is registered on its housing).</input_port>
      <input_port name="grasp_pitch_rad" type="double" default="0.17">Pitch of the grasp about T&apos;s y (the approach leaning toward the plug&apos;s tip), rad.</input_port>
      <input_port name="grasp_depth_m" type="double" default="0.0015">Depth of the overmould&apos;s centre inside the finger tips, m.</input_port>
      <input_port name="approach_height_m" type="double" default="0.05">TCP height above the grasp before descending, m.</input_port>
      <input_port name="grasp_back_m" type="double" default="0">How far behind the overmould&apos;s centre, along the plug, the fingers grasp it, m.</input_port>
      <output_port name="grasp" type="Pose3">TCP pose of the grasp across the overmould.</output_port>
      <output_port name="above" type="Pose3">TCP pose above the grasp.</output_port>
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
    <Action ID="PlanEscape">
      <MetadataFields><Metadata description="Looks at the cable about the inserted plug with the overhead camera and plans the opened fingers&apos; shortest way out (back along them, across, then up) that keeps the gripper off the seen cable and the plug."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The socket, in B (the cloud is registered on its housing).</input_port>
      <input_port name="max_width_m" type="double" default="0.1">Widest opening tried (also half way to it, and none wider), m.</input_port>
      <input_port name="retract_m" type="double" default="0.02">Longest move back along the fingers, m (tried at none, a quarter, a half and all of it).</input_port>
      <input_port name="side_step_m" type="double" default="0.02">Step of the moves across the fingers, m.</input_port>
      <input_port name="side_max_m" type="double" default="0.1">Longest move across the fingers either way, m.</input_port>
      <input_port name="margin_m" type="double" default="0.008">Clearance kept between the gripper and a seen cable point, m.</input_port>
      <input_port name="plug_margin_m" type="double" default="0.003">Clearance kept between the gripper and the plug, m.</input_port>
      <input_port name="lift_check_m" type="double" default="0.15">How high the lift is checked, m.</input_port>
      <input_port name="plug_depth_m" type="double" default="0.011">Depth of the plug&apos;s tip down the receptacle, m.</input_port>
      <input_port name="min_height_m" type="double" default="0.008">Cable points higher than this count, m (the cable on the board is below the fingers).</input_port>
      <input_port name="reach_m" type="double" default="0.25">Cable points nearer the socket than this count, m.</input_port>
      <input_port name="near_m" type="double" default="0.05">Horizontal distance from the socket within which the cable off the plug&apos;s top is looked for, m.</input_port>
      <input_port name="min_points" type="int" default="5">Fewest cable points there for it to count as seen; fewer, it is assumed hidden behind the gripper.</input_port>
      <input_port name="hidden_fan_rad" type="double" default="0.6">Half angle of the fan of arcs back along the fingers where a hidden cable is assumed, rad.</input_port>
      <output_port name="width" type="double">Opening the fingers widen to first, m.</output_port>
      <output_port name="escape" type="Pose3">TCP pose after the move back along the fingers, in B.</output_port>
      <output_port name="aside" type="Pose3">TCP pose after the move across them, where the lift starts, in B.</output_port>
    </Action>
    <Action ID="PlanInsert">
      <MetadataFields><Metadata description="Plans the insertion primitive: where the camera sees the board clear of the arm, and the plug pointing down above the socket."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The socket, in B.</input_port>
      <input_port name="grasp_pitch_rad" type="double" default="0.17">Pitch of the plug&apos;s grasp about T&apos;s y, rad (as LocatePlug&apos;s).</input_port>
      <input_port name="grasp_depth_m" type="double" default="0.0015">Depth of the overmould&apos;s centre inside the finger tips, m (as LocatePlug&apos;s).</input_port>
      <input_port name="hover_m" type="double" default="0.02">Plug tip&apos;s height above the housing&apos;s top before descending, m.</input_port>
      <input_port name="descend_margin_m" type="double" default="0.006">How far below the housing&apos;s top the descent may go, m.</input_port>
      <input_port name="straight_in_m" type="double" default="0.006">Depth into the receptacle that shows the plug went straight in, m.</input_port>
      <input_port name="deep_check_m" type="double" default="0.009">Depth into the receptacle that counts as in, from the start point&apos;s height, m.</input_port>
      <input_port name="key_check_m" type="double" default="0.0008">Depth into the receptacle, from the start point&apos;s height, of a plug stopped on the key, m.</input_port>
      <input_port name="park_x_m" type="double" default="0.30">Where the TCP waits while the camera looks: x in B, m.</input_port>
      <input_port name="park_y_m" type="double" default="0.01">... y in B, m.</input_port>
      <input_port name="park_z_m" type="double" default="0.25">... z in B, m.</input_port>
      <output_port name="above" type="Pose3">TCP pose with the plug pointing down above the socket.</output_port>
      <output_port name="tip_in_tool" type="Vector3">The plug&apos;s tip in T once grasped, m.</output_port>
      <output_port name="descend_m" type="double">Longest descent looking for contact, m.</output_port>
      <output_port name="park" type="Pose3">TCP pose while the camera looks.</output_port>
      <output_port name="deep_m" type="double">How far below the start a TCP with the plug in deep enough is, m.</output_port>
      <output_port name="key_m" type="double">How far below the start a TCP with the plug on the key is, m.</output_port>
      <output_port name="in_depth_m" type="double">How far below the start a TCP with the plug straight in is, m.</output_port>
    </Action>
    <Action ID="ReadTcpPose">
      <MetadataFields><Metadata description="Writes the measured TCP pose, in B, to a blackboard entry."/></MetadataFields>
      <output_port name="pose" type="Pose3">The measured TCP pose in B.</output_port>
    </Action>
    <Action ID="ReadTension">
      <MetadataFields><Metadata description="Writes the tension the pad feels now to a blackboard entry (a tare)."/></MetadataFields>
      <output_port name="tension_n" type="double">The shear along the cable now, N.</output_port>
    </Action>
    <Action ID="SampleNearPoint">
      <MetadataFields><Metadata description="Draws a start point near a centre (the centre first), seeded from the blackboard so a run repeats exactly."/></MetadataFields>
      <input_port name="center" type="Pose3">The nominal start pose, in B.</input_port>
      <input_port name="radius_m" type="double" default="0.003">Radius of the disc samples are drawn from, m.</input_port>
      <input_port name="seed" type="int" default="0">Seed for the generator (read on the first draw).</input_port>
      <input_port name="first_exact" type="bool" default="true">Whether the first draw is the centre itself.</input_port>
      <output_port name="sample" type="Pose3">The drawn pose, in B.</output_port>
    </Action>
    <Action ID="SpiralForceSearch">
      <MetadataFields><Metadata description="Presses down along B&apos;s z with a force while the position axes follow an Archimedean spiral about the start."/></MetadataFields>
      <input_port name="force_n" type="double" default="2.0">Force the tool exerts downward, N.</input_port>
      <input_port name="pitch_m" type="double" default="0.0005">Distance between the spiral&apos;s turns, m.</input_port>
      <input_port name="max_radius_m" type="double" default="0.003">Radius the spiral stops growing at, m (0: press in place).</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.004">Speed along the spiral, m/s.</input_port>
      <input_port name="compliant_speed_m_per_s" type="double" default="0.01">Speed limit along the compliant axis, m/s.</input_port>
      <input_port name="duration_s" type="double" default="10.0">How long to search before succeeding, s.</input_port>
      <input_port name="compliant_xy" type="bool" default="false">Whether B&apos;s x and y are compliant with no force as well (the spiral then only moves the targets).</input_port>
    </Action>
    <Condition ID="TensionAbove">
      <MetadataFields><Metadata description="Succeeds while the shear along the cable (its tension, or a push along it) exceeds a threshold."/></MetadataFields>
      <input_port name="threshold_n" type="double" default="0.8">Tension above the tare, N.</input_port>
      <input_port name="offset_n" type="double" default="0">Tare subtracted first (from ReadTension), N.</input_port>
    </Condition>
    <Action ID="ToolOffsetPose">
      <MetadataFields><Metadata description="Writes the measured TCP pose moved by an offset given in the tool frame."/></MetadataFields>
      <input_port name="offset_in_tool" type="Vector3">The offset, in T, m.</input_port>
      <output_port name="pose" type="Pose3">The moved pose, in B.</output_port>
    </Action>
    <Condition ID="TorqueSpike">
      <MetadataFields><Metadata description="Succeeds while the in-plane torque of the given sign, or its rate, exceeds a threshold."/></MetadataFields>
      <input_port name="threshold_nm" type="double" default="0.004">Torque, N m.</input_port>
      <input_port name="rate_threshold_nm_per_s" type="double" default="inf">Torque rate, N m/s (inf: ignore the rate).</input_port>
      <input_port name="sign" type="std::string" default="any">ccw (positive on screen), cw, or any.</input_port>
    </Condition>
    <Action ID="TurnHalfAbout">
      <MetadataFields><Metadata description="Turns a pose half a turn about the vertical through a point given in the pose&apos;s own frame."/></MetadataFields>
      <input_port name="pose" type="Pose3">The pose, in B.</input_port>
      <input_port name="pivot_in_tool" type="Vector3">The point turned about, in the pose&apos;s frame, m.</input_port>
      <output_port name="turned" type="Pose3">The turned pose, in B.</output_port>
    </Action>
    <SubTree ID="insert">
      <MetadataFields><Metadata description="Insertion: find the plug by camera and grasp its overmould, turn it down above the socket, down until contact, spiral search under force control until it falls in, push and check the depth; a stop on the key turns it half a turn; failed attempts retreat and re-sample the start near the socket."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The socket's pose in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture's pose in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture's pose in B (the socket itself).</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the previous primitive ended, in B.</input_port>
      <output_port name="end_pose" type="Pose3">TCP pose where this primitive ends, in B.</output_port>
      <input_port name="seed" type="int" default="0">Seed for re-sampling the start point.</input_port>
      <input_port name="grip_force_n" type="double" default="2.0">Tactile grip force that ends the grasp of the overmould, N.</input_port>
      <input_port name="contact_gate_m" type="double" default="0.012">How far below the attempt's start a felt force may count as the housing, m.</input_port>
      <input_port name="latch_dip_m" type="double" default="0.0003">Depth of the tip below the housing&apos;s top face that confirms the force drop and torque latch, m.</input_port>
      <input_port name="plug_grasp_force_n" type="double" default="30.0">Gripper force holding the plug, N (firm: a light hold lets the plug slide and tilt in the fingers at the first touch).</input_port>
      <input_port name="descend_speed_m_per_s" type="double" default="0.005">Speed limit of the force-controlled descent onto the housing, m/s.</input_port>
      <input_port name="descend_s" type="double" default="6.0">Longest force-controlled descent, s.</input_port>
      <input_port name="release_force_n" type="double" default="0.3">Tactile grip force that ends the release, N.</input_port>
      <input_port name="open_width_m" type="double" default="0.03">Finger opening to let go of the cable, straddle the overmould and release it, m.</input_port>
      <input_port name="lift_m" type="double" default="0.05">Lift off the cable, and of the plug once grasped, m (also the approach height over it).</input_port>
      <input_port name="grasp_pitch_rad" type="double" default="0.17">Pitch of the plug&apos;s grasp about T&apos;s y (the approach leaning toward its tip; the wrist then rises off the board with the plug pointing down), rad.</input_port>
      <input_port name="grasp_depth_m" type="double" default="0.0015">Depth of the overmould&apos;s centre inside the finger tips at the grasp, m.</input_port>
      <input_port name="grasp_back_m" type="double" default="0.003">How far behind the overmould&apos;s centre, along the plug, the fingers grasp it, m.</input_port>
      <input_port name="hover_m" type="double" default="0.02">Plug tip&apos;s height above the housing&apos;s top before descending, m.</input_port>
      <input_port name="descend_margin_m" type="double" default="0.015">How far below the housing&apos;s top the descent may go, m.</input_port>
      <input_port name="straight_in_m" type="double" default="0.006">Depth into the receptacle that shows the plug went straight in, m.</input_port>
      <input_port name="deep_check_m" type="double" default="0.009">Depth into the receptacle, from the start point&apos;s height, that counts as in (the grasp&apos;s place along the plug is known to a couple of mm), m.</input_port>
      <input_port name="key_check_m" type="double" default="0.0008">Depth into the receptacle, from the start point&apos;s height, of a plug stopped on the key (the wrong way round), m.</input_port>
      <input_port name="max_attempts" type="int" default="4">Insertion attempts before giving up.</input_port>
      <input_port name="resample_radius_m" type="double" default="0.0015">Radius the start point is re-sampled in, m.</input_port>
      <input_port name="contact_force_n" type="double" default="0.5">Force along the cable that shows contact with the housing, N.</input_port>
      <input_port name="press_force_n" type="double" default="2.0">Downward force kept during the exploration, N.</input_port>
      <input_port name="ease_s" type="double" default="0.5">How long a jammed (or unfound) plug is pressed with x and y compliant before its depth is checked, s.</input_port>
      <input_port name="jam_force_n" type="double" default="15.0">Wrist force that ends an exploration as jammed (the plug caught on the opening while the spiral moves it sideways), N: the attempt withdraws and re-samples instead of driving into the protective stop.</input_port>
      <input_port name="spiral_pitch_m" type="double" default="0.0005">Distance between the exploration spiral&apos;s turns, m.</input_port>
      <input_port name="spiral_radius_m" type="double" default="0.003">Radius the exploration spiral grows to, m.</input_port>
      <input_port name="spiral_speed_m_per_s" type="double" default="0.004">Speed along the exploration spiral, m/s.</input_port>
      <input_port name="explore_s" type="double" default="12.0">Longest exploration, s.</input_port>
      <input_port name="drop_rate_n_per_s" type="double" default="5.0">Rate of fall of the force along the cable that shows the plug fell in, N/s.</input_port>
      <input_port name="fell_in_torque_nm" type="double" default="0.004">Torque that shows the plug is caught in the receptacle, N m.</input_port>
      <input_port name="fell_in_depth_m" type="double" default="0.0006">Sinking below the contact that shows the plug fell in, m.</input_port>
      <input_port name="push_force_n" type="double" default="3.0">Downward force of the final push, N.</input_port>
      <input_port name="push_s" type="double" default="2.0">Longest final push, s.</input_port>
      <input_port name="insert_depth_m" type="double" default="0.0112">Depth of the tip below the housing&apos;s top face that ends the push, m.</input_port>
      <input_port name="key_stop_depth_m" type="double" default="0.0005">Least depth of the tip below the housing&apos;s top face of a plug stopped on the key (wrong way round), m.</input_port>
      <input_port name="key_max_m" type="double" default="0.0025">Greatest depth of the tip below the housing&apos;s top face of a plug stopped on the key, m (the tongue is 1 mm down).</input_port>
      <input_port name="in_opening_m" type="double" default="0.0005">Depth of the tip below the housing&apos;s top face that shows it is in the opening, m.</input_port>
      <input_port name="inserted_m" type="double" default="0.0105">Depth of the tip below the housing&apos;s top face that counts as inserted, m.</input_port>
      <input_port name="rest_s" type="double" default="0.3">How long the tip rests pressed on the top face before its height is read, s.</input_port>
      <input_port name="touch_offset_in_tool" type="Vector3" default="0;0;-0.0055">Offset in T from above the socket to above the housing&apos;s top face beside the opening, where the tip first touches to find the face&apos;s height in the tool, m.</input_port>
      <input_port name="settle_force_n" type="double" default="1.0">Downward force while the inserted plug settles between the receptacle&apos;s walls, N.</input_port>
      <input_port name="settle_speed_m_per_s" type="double" default="0.005">Speed limit of the settling, m/s.</input_port>
      <input_port name="settle_s" type="double" default="0.6">How long the plug settles, s.</input_port>
      <input_port name="escape_retract_m" type="double" default="0.02">Longest move back along the opened fingers off the released plug, m (tried at none, a quarter, a half and all of it).</input_port>
      <input_port name="escape_max_width_m" type="double" default="0.1">Widest opening the way out tries, m.</input_port>
      <input_port name="escape_side_step_m" type="double" default="0.02">Step of the moves across the fingers out from under the cable, m.</input_port>
      <input_port name="escape_side_max_m" type="double" default="0.1">Longest move across the fingers either way, m.</input_port>
      <input_port name="escape_margin_m" type="double" default="0.008">Clearance the way out keeps between the gripper and a seen cable point, m.</input_port>
      <input_port name="escape_plug_margin_m" type="double" default="0.003">Clearance the way out keeps between the gripper and the plug, m.</input_port>
      <input_port name="release_grasp_force_n" type="double" default="5.0">Gripper force the plug is held with just before the release, N.</input_port>
      <input_port name="release_width_m" type="double" default="0.03">Finger opening that lets go of the plug, m (a little: wide, a finger swept the cable beside the housing aside).</input_port>
      <input_port name="ease_off_m" type="double" default="0.0005">Rise after the push before letting go, m (the fingers off the housing&apos;s top).</input_port>
      <input_port name="retreat_m" type="double" default="0.01">Withdrawal after a failed attempt, m.</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
