within HexapodLeg;
model LegDynamic "Dynamic hexapod leg: rigid bodies with mass and inertia under gravity, driven by torque-limited hobby servos"
  parameter Types.Length L1 = 0.05 "Length of link 1 (hip axis z_0 to knee axis z_1), DH a_1";
  parameter Types.Length L2 = 0.10 "Length of link 2 (knee axis to ankle axis), DH a_2";
  parameter Types.Length L3 = 0.10 "Length of link 3 (ankle axis to foot tip), DH a_3";
  parameter Types.Acceleration g = 9.80665 "Gravitational acceleration, along -z of the base frame 0";

  parameter Types.Mass m_1 = 0.075 "Mass of link 1 (coxa bracket 20 g + knee servo 55 g)";
  parameter Types.Position rc_1_x = 0.036 "Centre of mass of link 1, x in its joint frame (along the link)";
  parameter Types.Position rc_1_y = 0 "Centre of mass of link 1, y in its joint frame";
  parameter Types.Position rc_1_z = 0 "Centre of mass of link 1, z in its joint frame (along the hip axis)";
  parameter Types.Inertia I_1_xx = 1.02e-5 "Inertia of link 1 about its centre of mass, xx, joint-frame axes";
  parameter Types.Inertia I_1_yy = 1.68e-5 "Inertia of link 1 about its centre of mass, yy, joint-frame axes";
  parameter Types.Inertia I_1_zz = 2.35e-5 "Inertia of link 1 about its centre of mass, zz, joint-frame axes";
  parameter Types.Inertia I_1_xy = 0 "Inertia of link 1 about its centre of mass, product xy (tensor element)";
  parameter Types.Inertia I_1_xz = 0 "Inertia of link 1 about its centre of mass, product xz (tensor element)";
  parameter Types.Inertia I_1_yz = 0 "Inertia of link 1 about its centre of mass, product yz (tensor element)";

  parameter Types.Mass m_2 = 0.085 "Mass of link 2 (femur brackets 30 g + ankle servo 55 g)";
  parameter Types.Position rc_2_x = 0.0759 "Centre of mass of link 2, x in its joint frame (along the link)";
  parameter Types.Position rc_2_y = 0 "Centre of mass of link 2, y in its joint frame";
  parameter Types.Position rc_2_z = 0 "Centre of mass of link 2, z in its joint frame (along the knee axis)";
  parameter Types.Inertia I_2_xx = 1.02e-5 "Inertia of link 2 about its centre of mass, xx, joint-frame axes";
  parameter Types.Inertia I_2_yy = 7.21e-5 "Inertia of link 2 about its centre of mass, yy, joint-frame axes";
  parameter Types.Inertia I_2_zz = 6.54e-5 "Inertia of link 2 about its centre of mass, zz, joint-frame axes";
  parameter Types.Inertia I_2_xy = 0 "Inertia of link 2 about its centre of mass, product xy (tensor element)";
  parameter Types.Inertia I_2_xz = 0 "Inertia of link 2 about its centre of mass, product xz (tensor element)";
  parameter Types.Inertia I_2_yz = 0 "Inertia of link 2 about its centre of mass, product yz (tensor element)";

  parameter Types.Mass m_3 = 0.035 "Mass of link 3 (tibia 30 g + rubber foot 5 g)";
  parameter Types.Position rc_3_x = 0.0571 "Centre of mass of link 3, x in its joint frame (along the link)";
  parameter Types.Position rc_3_y = 0 "Centre of mass of link 3, y in its joint frame";
  parameter Types.Position rc_3_z = 0 "Centre of mass of link 3, z in its joint frame (along the ankle axis)";
  parameter Types.Inertia I_3_xx = 1.0e-6 "Inertia of link 3 about its centre of mass, xx, joint-frame axes";
  parameter Types.Inertia I_3_yy = 3.57e-5 "Inertia of link 3 about its centre of mass, yy, joint-frame axes";
  parameter Types.Inertia I_3_zz = 3.57e-5 "Inertia of link 3 about its centre of mass, zz, joint-frame axes";
  parameter Types.Inertia I_3_xy = 0 "Inertia of link 3 about its centre of mass, product xy (tensor element)";
  parameter Types.Inertia I_3_xz = 0 "Inertia of link 3 about its centre of mass, product xz (tensor element)";
  parameter Types.Inertia I_3_yz = 0 "Inertia of link 3 about its centre of mass, product yz (tensor element)";

  parameter Types.Torque tau_stall_1 = 1.08 "Stall torque of the hip servo (11 kgf.cm at 6 V)";
  parameter Types.Torque tau_stall_2 = 1.08 "Stall torque of the knee servo (11 kgf.cm at 6 V)";
  parameter Types.Torque tau_stall_3 = 1.08 "Stall torque of the ankle servo (11 kgf.cm at 6 V)";
  parameter Types.RotationalDampingConstant Kp_1 = 0.5 "Proportional gain of the hip speed loop";
  parameter Types.RotationalDampingConstant Kp_2 = 0.5 "Proportional gain of the knee speed loop";
  parameter Types.RotationalDampingConstant Kp_3 = 0.5 "Proportional gain of the ankle speed loop";
  parameter Types.RotationalSpringConstant Ki_1 = 40 "Integral gain of the hip speed loop";
  parameter Types.RotationalSpringConstant Ki_2 = 40 "Integral gain of the knee speed loop";
  parameter Types.RotationalSpringConstant Ki_3 = 40 "Integral gain of the ankle speed loop";
  parameter Types.Time Taw_1 = 0.02 "Anti-windup tracking time constant of the hip servo";
  parameter Types.Time Taw_2 = 0.02 "Anti-windup tracking time constant of the knee servo";
  parameter Types.Time Taw_3 = 0.02 "Anti-windup tracking time constant of the ankle servo";
  parameter Types.RotationalDampingConstant b_1 = 0.144 "Viscous friction of the hip joint (stall torque / no-load speed 7.48 rad/s)";
  parameter Types.RotationalDampingConstant b_2 = 0.144 "Viscous friction of the knee joint (stall torque / no-load speed 7.48 rad/s)";
  parameter Types.RotationalDampingConstant b_3 = 0.144 "Viscous friction of the ankle joint (stall torque / no-load speed 7.48 rad/s)";
  parameter Types.Inertia J_rotor_1 = 5e-8 "Rotor inertia of the hip servo motor, at the motor shaft";
  parameter Types.Inertia J_rotor_2 = 5e-8 "Rotor inertia of the knee servo motor, at the motor shaft";
  parameter Types.Inertia J_rotor_3 = 5e-8 "Rotor inertia of the ankle servo motor, at the motor shaft";
  parameter Types.Ratio N_1 = 170 "Gear ratio of the hip servo, motor speed over joint speed";
  parameter Types.Ratio N_2 = 170 "Gear ratio of the knee servo, motor speed over joint speed";
  parameter Types.Ratio N_3 = 170 "Gear ratio of the ankle servo, motor speed over joint speed";

  input Types.AngularVelocity qdot_cmd_1(start = 0) "Hip joint speed command d(theta_1)/dt, to the hip servo";
  input Types.AngularVelocity qdot_cmd_2(start = 0) "Knee joint speed command d(theta_2)/dt, to the knee servo";
  input Types.AngularVelocity qdot_cmd_3(start = 0) "Ankle joint speed command d(theta_3)/dt, to the ankle servo";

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
  output Types.AngularVelocity qd_1 = hip.w "Hip joint speed d(theta_1)/dt (sensed)";
  output Types.AngularVelocity qd_2 = knee.w "Knee joint speed d(theta_2)/dt (sensed)";
  output Types.AngularVelocity qd_3 = ankle.w "Ankle joint speed d(theta_3)/dt (sensed)";
  output Types.Torque tau_1 = hip_servo.tau "Hip actuator torque at the joint output, limited to tau_stall_1";
  output Types.Torque tau_2 = knee_servo.tau "Knee actuator torque at the joint output, limited to tau_stall_2";
  output Types.Torque tau_3 = ankle_servo.tau "Ankle actuator torque at the joint output, limited to tau_stall_3";
  output Real sat_1(unit = "1") = hip_servo.saturated "1 while the hip servo's torque demand exceeds its stall torque, else 0";
  output Real sat_2(unit = "1") = knee_servo.saturated "1 while the knee servo's torque demand exceeds its stall torque, else 0";
  output Real sat_3(unit = "1") = ankle_servo.saturated "1 while the ankle servo's torque demand exceeds its stall torque, else 0";
  output Types.Torque tau_grav_1 = tau_g[1] "Hip torque that holds the leg still against gravity at the current angles";
  output Types.Torque tau_grav_2 = tau_g[2] "Knee torque that holds the leg still against gravity at the current angles";
  output Types.Torque tau_grav_3 = tau_g[3] "Ankle torque that holds the leg still against gravity at the current angles";

  Base base "Base frame 0 on the robot body";
  Revolute hip(phi(start = 1.5707963267948966), w(start = 0, fixed = true)) "Joint 1 (hip), about z_0; starts at 90 deg; its speed hip.w is a state";
  DHLink link1(alpha = -1.5707963267948966) "Link 1: a_1 = L1, alpha_1 = -90 deg";
  Revolute knee(phi(start = 0.8726646259971648), w(start = 0, fixed = true)) "Joint 2 (knee), about z_1; starts at 50 deg; its speed knee.w is a state";
  DHLink link2(alpha = 0) "Link 2: a_2 = L2, alpha_2 = 0";
  Revolute ankle(phi(start = 1.5707963267948966), w(start = 0, fixed = true)) "Joint 3 (ankle), about z_2; starts at 90 deg; its speed ankle.w is a state";
  DHLink link3(alpha = 0) "Link 3: a_3 = L3, alpha_3 = 0; frame_b is the foot frame 3";
  Body body1 "Rigid body of link 1, fixed in link1.frame_a";
  Body body2 "Rigid body of link 2, fixed in link2.frame_a";
  Body body3 "Rigid body of link 3, fixed in link3.frame_a";
  ServoJoint hip_servo "Hip servo: speed loop, torque limit, friction, reflected rotor inertia";
  ServoJoint knee_servo "Knee servo: speed loop, torque limit, friction, reflected rotor inertia";
  ServoJoint ankle_servo "Ankle servo: speed loop, torque limit, friction, reflected rotor inertia";
  LinearSolve3 fd "Forward dynamics: joint accelerations = M^-1 (tau - friction - h), explicitly";

  Real e_1[3](each unit = "1") "Axis of joint 1 (z_0), resolved in the base frame";
  Real e_2[3](each unit = "1") "Axis of joint 2 (z_1), resolved in the base frame";
  Real e_3[3](each unit = "1") "Axis of joint 3 (z_2), resolved in the base frame";
  Types.Position jv_1_1[3] "Velocity of body 1's centre of mass per unit speed of joint 1 (Jacobian column, m/rad), resolved in the base frame";
  Types.Position jv_2_1[3] "Velocity of body 2's centre of mass per unit speed of joint 1 (Jacobian column, m/rad), resolved in the base frame";
  Types.Position jv_2_2[3] "Velocity of body 2's centre of mass per unit speed of joint 2 (Jacobian column, m/rad), resolved in the base frame";
  Types.Position jv_3_1[3] "Velocity of body 3's centre of mass per unit speed of joint 1 (Jacobian column, m/rad), resolved in the base frame";
  Types.Position jv_3_2[3] "Velocity of body 3's centre of mass per unit speed of joint 2 (Jacobian column, m/rad), resolved in the base frame";
  Types.Position jv_3_3[3] "Velocity of body 3's centre of mass per unit speed of joint 3 (Jacobian column, m/rad), resolved in the base frame";
  Types.Inertia M[3, 3] "Joint-space mass matrix M(q), reflected rotor inertias included (joint coordinates)";
  Types.Torque h[3] "Bias torques h(q, qd): Coriolis, centrifugal and gravity, one per joint";
  Types.Torque tau_g[3] "Gravity torques g(q), one per joint: the torques that hold the leg still";
equation
  // Kinematic chain, as in Leg.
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

  // Each body rides in its link's joint frame.
  body1.frame_a.r_0 = link1.frame_a.r_0;
  body1.frame_a.R = link1.frame_a.R;
  body2.frame_a.r_0 = link2.frame_a.r_0;
  body2.frame_a.R = link2.frame_a.R;
  body3.frame_a.r_0 = link3.frame_a.r_0;
  body3.frame_a.R = link3.frame_a.R;
  body1.m = m_1;
  body1.r_cm_a = {rc_1_x, rc_1_y, rc_1_z};
  body1.I_a = {{I_1_xx, I_1_xy, I_1_xz}, {I_1_xy, I_1_yy, I_1_yz}, {I_1_xz, I_1_yz, I_1_zz}};
  body2.m = m_2;
  body2.r_cm_a = {rc_2_x, rc_2_y, rc_2_z};
  body2.I_a = {{I_2_xx, I_2_xy, I_2_xz}, {I_2_xy, I_2_yy, I_2_yz}, {I_2_xz, I_2_yz, I_2_zz}};
  body3.m = m_3;
  body3.r_cm_a = {rc_3_x, rc_3_y, rc_3_z};
  body3.I_a = {{I_3_xx, I_3_xy, I_3_xz}, {I_3_xy, I_3_yy, I_3_yz}, {I_3_xz, I_3_yz, I_3_zz}};

  // Joint axes: z of the frame each joint turns about.
  e_1 = {hip.frame_a.R[1, 3], hip.frame_a.R[2, 3], hip.frame_a.R[3, 3]};
  e_2 = {knee.frame_a.R[1, 3], knee.frame_a.R[2, 3], knee.frame_a.R[3, 3]};
  e_3 = {ankle.frame_a.R[1, 3], ankle.frame_a.R[2, 3], ankle.frame_a.R[3, 3]};

  // Forward recursion of velocities and of accelerations at zero joint
  // acceleration (the body is still; gravity as an upward base acceleration).
  body1.w = e_1 * hip.w;
  body2.w = body1.w + e_2 * knee.w;
  body3.w = body2.w + e_3 * ankle.w;
  body1.dw = {0, 0, 0};
  body2.dw = body1.dw + cross(body1.w, e_2) * knee.w;
  body3.dw = body2.dw + cross(body2.w, e_3) * ankle.w;
  body1.a_a = {0, 0, g};
  body2.a_a = body1.a_a + cross(body1.dw, link1.frame_b.r_0 - link1.frame_a.r_0) + cross(body1.w, cross(body1.w, link1.frame_b.r_0 - link1.frame_a.r_0));
  body3.a_a = body2.a_a + cross(body2.dw, link2.frame_b.r_0 - link2.frame_a.r_0) + cross(body2.w, cross(body2.w, link2.frame_b.r_0 - link2.frame_a.r_0));

  // Centre-of-mass Jacobian columns: joint j moves body i's centre of mass
  // at e_j x (r_cm_i - o_j) per unit speed (j <= i; zero otherwise).
  jv_1_1 = cross(e_1, body1.r_cm - hip.frame_a.r_0);
  jv_2_1 = cross(e_1, body2.r_cm - hip.frame_a.r_0);
  jv_2_2 = cross(e_2, body2.r_cm - knee.frame_a.r_0);
  jv_3_1 = cross(e_1, body3.r_cm - hip.frame_a.r_0);
  jv_3_2 = cross(e_2, body3.r_cm - knee.frame_a.r_0);
  jv_3_3 = cross(e_3, body3.r_cm - ankle.frame_a.r_0);

  // Mass matrix M = sum_i m_i Jv_i' Jv_i + Jw_i' I_i Jw_i, plus J_rotor N^2 on the diagonal.
  M[1, 1] = body1.m * (jv_1_1 * jv_1_1) + body2.m * (jv_2_1 * jv_2_1) + body3.m * (jv_3_1 * jv_3_1) + e_1 * ((body1.I + body2.I + body3.I) * e_1) + hip_servo.J_reflected;
  M[1, 2] = body2.m * (jv_2_1 * jv_2_2) + body3.m * (jv_3_1 * jv_3_2) + e_1 * ((body2.I + body3.I) * e_2);
  M[1, 3] = body3.m * (jv_3_1 * jv_3_3) + e_1 * (body3.I * e_3);
  M[2, 1] = M[1, 2];
  M[2, 2] = body2.m * (jv_2_2 * jv_2_2) + body3.m * (jv_3_2 * jv_3_2) + e_2 * ((body2.I + body3.I) * e_2) + knee_servo.J_reflected;
  M[2, 3] = body3.m * (jv_3_2 * jv_3_3) + e_2 * (body3.I * e_3);
  M[3, 1] = M[1, 3];
  M[3, 2] = M[2, 3];
  M[3, 3] = body3.m * (jv_3_3 * jv_3_3) + e_3 * (body3.I * e_3) + ankle_servo.J_reflected;

  // Bias torques h = sum_i Jv_i' f_i + Jw_i' t_i (Newton-Euler at zero joint acceleration).
  h[1] = jv_1_1 * body1.f + jv_2_1 * body2.f + jv_3_1 * body3.f + e_1 * (body1.t + body2.t + body3.t);
  h[2] = jv_2_2 * body2.f + jv_3_2 * body3.f + e_2 * (body2.t + body3.t);
  h[3] = jv_3_3 * body3.f + e_3 * body3.t;

  // Gravity alone: weights m_i g along -z, carried by the joints.
  tau_g[1] = g * (body1.m * jv_1_1[3] + body2.m * jv_2_1[3] + body3.m * jv_3_1[3]);
  tau_g[2] = g * (body2.m * jv_2_2[3] + body3.m * jv_3_2[3]);
  tau_g[3] = g * body3.m * jv_3_3[3];

  // Servos: speed commands in, torques out.
  hip_servo.tau_stall = tau_stall_1;
  hip_servo.K_p = Kp_1;
  hip_servo.K_i = Ki_1;
  hip_servo.T_aw = Taw_1;
  hip_servo.b = b_1;
  hip_servo.J_rotor = J_rotor_1;
  hip_servo.N = N_1;
  knee_servo.tau_stall = tau_stall_2;
  knee_servo.K_p = Kp_2;
  knee_servo.K_i = Ki_2;
  knee_servo.T_aw = Taw_2;
  knee_servo.b = b_2;
  knee_servo.J_rotor = J_rotor_2;
  knee_servo.N = N_2;
  ankle_servo.tau_stall = tau_stall_3;
  ankle_servo.K_p = Kp_3;
  ankle_servo.K_i = Ki_3;
  ankle_servo.T_aw = Taw_3;
  ankle_servo.b = b_3;
  ankle_servo.J_rotor = J_rotor_3;
  ankle_servo.N = N_3;
  hip_servo.w_cmd = qdot_cmd_1;
  knee_servo.w_cmd = qdot_cmd_2;
  ankle_servo.w_cmd = qdot_cmd_3;
  hip_servo.w = hip.w;
  knee_servo.w = knee.w;
  ankle_servo.w = ankle.w;

  // Forward dynamics in explicit form: M qdd = tau - b qd - h, solved by Cramer's rule.
  fd.A = M;
  fd.b = {hip_servo.tau - hip_servo.tau_friction - h[1], knee_servo.tau - knee_servo.tau_friction - h[2], ankle_servo.tau - ankle_servo.tau_friction - h[3]};
  der(hip.w) = fd.x[1];
  der(knee.w) = fd.x[2];
  der(ankle.w) = fd.x[3];
  annotation (
    experiment(StartTime = 0, StopTime = 2, Interval = 0.001),
    Documentation(info = "<html>
<p>The leg of <code>Leg</code> (same frames, links, DH table, inputs and
outputs) with physics: each link a rigid body, gravity along -z of the base
frame (the body is still), and each joint driven by a hobby servo
(<code>ServoJoint</code>): a PI speed loop whose torque is limited to the
stall torque, viscous friction, and the motor's rotor inertia reflected
through the gearbox. Outputs added to those of <code>Leg</code>: joint speeds
<code>qd_i</code>, actuator torques <code>tau_i</code>, saturation flags
<code>sat_i</code> and the static gravity torques <code>tau_grav_i</code>.
The leg swings in the air: ground contact is not modelled.</p>
<p>Equations of motion <code>M(q) qdd + h(q, qd) = tau - b qd</code>, with
<code>M</code> and <code>h</code> assembled from the bodies' centre-of-mass
Jacobians and their Newton-Euler loads at zero joint acceleration, and
solved explicitly (<code>LinearSolve3</code>).</p>
<h4>Default parameters: where the numbers come from</h4>
<ul>
<li>Servos: a standard-size metal-gear hobby servo of the TowerPro MG996R
class, as on many 3-DOF hexapods with 100 mm femur and tibia: 55 g, case
40.7 x 19.7 x 42.9 mm, stall torque 11 kgf.cm = 1.08 N.m and no-load speed
0.14 s/60 deg = 7.48 rad/s at 6 V (data sheet). The hip servo sits on the
body and does not move; the knee servo is carried by link 1 and the ankle
servo by link 2, each centred 10 mm before the joint it drives.</li>
<li>Friction <code>b = 1.08 / 7.48 = 0.144 N.m.s/rad</code>, so that a servo
at its stall torque cannot run faster than its rated no-load speed.</li>
<li>Rotor inertia 5e-8 kg.m2 (a 130-size brushed motor rotor) and gear
ratio 170 (a ~12 000 rpm motor over the 71 rpm output): estimates, not
data-sheet values; together 1.4e-3 kg.m2 at each joint, as much as the
links themselves.</li>
<li>Links: link 1 = 20 g aluminium bracket (slender rod, 0..L1) + knee servo
(box, shaft along the knee axis); link 2 = 30 g of brackets (rod 0..L2) +
ankle servo (box); link 3 = 30 g tibia (rod 0..L3) + 5 g rubber foot at the
tip. Centres of mass and inertias follow from these shapes by the parallel
axis theorem; the tibia's small xx inertia (1e-6 kg.m2) stands for its
width.</li>
<li>Speed loop: <code>K_p = 0.5 N.m.s/rad</code>, <code>K_i = 40 N.m/rad</code>,
<code>T_aw = 20 ms</code>: with about 3e-3 kg.m2 at the joint this is a
nearly critically damped loop at about 120 rad/s.</li>
</ul>
<p>Every body parameter is given in its link's joint frame
(<code>DHLink.frame_a</code>: x along the link, z along the axis of the joint
that turns the link). Initial angles: the start values of
<code>hip.phi</code>, <code>knee.phi</code>, <code>ankle.phi</code> (90, 50,
90 deg); initial speeds: <code>hip.w</code>, <code>knee.w</code>,
<code>ankle.w</code> (0).</p>
</html>"));
end LegDynamic;
