within HexapodLeg;
model Leg "Kinematic hexapod leg: three velocity-driven revolute joints in the study's DH frames"
  parameter Types.Length L1 = 0.05 "Length of link 1 (hip axis z_0 to knee axis z_1), DH a_1";
  parameter Types.Length L2 = 0.10 "Length of link 2 (knee axis to ankle axis), DH a_2";
  parameter Types.Length L3 = 0.10 "Length of link 3 (ankle axis to foot tip), DH a_3";

  input Types.AngularVelocity qdot_cmd_1(start = 0) "Hip joint speed command d(theta_1)/dt";
  input Types.AngularVelocity qdot_cmd_2(start = 0) "Knee joint speed command d(theta_2)/dt";
  input Types.AngularVelocity qdot_cmd_3(start = 0) "Ankle joint speed command d(theta_3)/dt";

  output Types.Angle q_1 = hip.phi "Hip joint angle theta_1 (sensed)";
  output Types.Angle q_2 = knee.phi "Knee joint angle theta_2 (sensed)";
  output Types.Angle q_3 = ankle.phi "Ankle joint angle theta_3 (sensed)";
  output Types.Position foot_x = link3.frame_b.r_0[1] "Foot (frame 3 origin) x, resolved in the base frame";
  output Types.Position foot_y = link3.frame_b.r_0[2] "Foot (frame 3 origin) y, resolved in the base frame";
  output Types.Position foot_z = link3.frame_b.r_0[3] "Foot (frame 3 origin) z, resolved in the base frame";
  output Types.Position knee_x = link1.frame_b.r_0[1] "Knee joint (frame 1 origin) x, resolved in the base frame";
  output Types.Position knee_y = link1.frame_b.r_0[2] "Knee joint (frame 1 origin) y, resolved in the base frame";
  output Types.Position knee_z = link1.frame_b.r_0[3] "Knee joint (frame 1 origin) z, resolved in the base frame";
  output Types.Position ankle_x = link2.frame_b.r_0[1] "Ankle joint (frame 2 origin) x, resolved in the base frame";
  output Types.Position ankle_y = link2.frame_b.r_0[2] "Ankle joint (frame 2 origin) y, resolved in the base frame";
  output Types.Position ankle_z = link2.frame_b.r_0[3] "Ankle joint (frame 2 origin) z, resolved in the base frame";

  Base base "Base frame 0 on the robot body";
  Revolute hip(phi(start = 1.5707963267948966)) "Joint 1 (hip), about z_0; starts at 90 deg";
  DHLink link1(alpha = -1.5707963267948966) "Link 1: a_1 = L1, alpha_1 = -90 deg";
  Revolute knee(phi(start = 0.8726646259971648)) "Joint 2 (knee), about z_1; starts at 50 deg";
  DHLink link2(alpha = 0) "Link 2: a_2 = L2, alpha_2 = 0";
  Revolute ankle(phi(start = 1.5707963267948966)) "Joint 3 (ankle), about z_2; starts at 90 deg";
  DHLink link3(alpha = 0) "Link 3: a_3 = L3, alpha_3 = 0; frame_b is the foot frame 3";
equation
  // Frames joined by written-out equalities, not connect(): rumoca 0.9.20 drops the
  // array members of connected connectors (see UsersGuide).
  hip.frame_a.r_0 = base.frame_b.r_0;
  hip.frame_a.R = base.frame_b.R;
  link1.frame_a.r_0 = hip.frame_b.r_0;
  link1.frame_a.R = hip.frame_b.R;
  knee.frame_a.r_0 = link1.frame_b.r_0;
  knee.frame_a.R = link1.frame_b.R;
  link2.frame_a.r_0 = knee.frame_b.r_0;
  link2.frame_a.R = knee.frame_b.R;
  ankle.frame_a.r_0 = link2.frame_b.r_0;
  ankle.frame_a.R = link2.frame_b.R;
  link3.frame_a.r_0 = ankle.frame_b.r_0;
  link3.frame_a.R = ankle.frame_b.R;
  link1.a = L1;
  link2.a = L2;
  link3.a = L3;
  hip.w = qdot_cmd_1;
  knee.w = qdot_cmd_2;
  ankle.w = qdot_cmd_3;
  annotation (
    experiment(StartTime = 0, StopTime = 2, Interval = 0.001),
    Documentation(info = "<html>
<p>The leg the study's Simscape model stood for. DH table (study, Table 1):</p>
<table border=\"1\"><tr><th>i</th><th>a_i</th><th>alpha_i</th><th>d_i</th><th>theta_i</th></tr>
<tr><td>1</td><td>L1</td><td>-90 deg</td><td>0</td><td>theta_1 (hip)</td></tr>
<tr><td>2</td><td>L2</td><td>0</td><td>0</td><td>theta_2 (knee)</td></tr>
<tr><td>3</td><td>L3</td><td>0</td><td>0</td><td>theta_3 (ankle)</td></tr></table>
<p>Inputs are joint speed commands; outputs are the sensed joint angles, the
foot position and the knee and ankle joint origins, all in the base frame.
Initial angles: the start values of <code>hip.phi</code>,
<code>knee.phi</code> and <code>ankle.phi</code> (90, 50, 90 deg).</p>
</html>"));
end Leg;
