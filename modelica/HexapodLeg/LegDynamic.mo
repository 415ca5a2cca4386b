within HexapodLeg;
model LegDynamic "Dynamic hexapod leg: rigid bodies with mass and inertia under gravity, driven by torque-limited hobby servos"
  parameter Types.Length L1 = 0.05 "Length of link 1 (hip axis z_0 to knee axis z_1), DH a_1";
  parameter Types.Length L2 = 0.10 "Length of link 2 (knee axis to ankle axis), DH a_2";
  parameter Types.Length L3 = 0.10 "Length of link 3 (ankle axis to foot tip), DH a_3";
  parameter Types.Acceleration g = 9.80665 "Gravitational acceleration, along -z of the base frame 0";

  parameter Types.LinearDensity rho_1 = 0.4 "Mass per length of link 1's coxa bracket (20 g over L1 = 50 mm): a uniform slender rod from the joint axis (x = 0) to the far end (x = L1)";
  parameter Types.InertiaPerLength j_tube_1 = 0 "Moment of inertia of link 1's tube about its own axis (x), per metre of its length";
  parameter Types.Mass m_end_1 = 0.055 "Mass of the end body of link 1: the knee servo, which drives the knee at the link's far end (fixed, does not scale)";
  parameter Types.Position rc_end_1_x = -0.01 "Centre of mass of link 1's end body relative to the far end (DH frame 1 origin), x, link 1's joint-frame axes";
  parameter Types.Position rc_end_1_y = 0 "Centre of mass of link 1's end body relative to the far end (DH frame 1 origin), y, link 1's joint-frame axes";
  parameter Types.Position rc_end_1_z = 0 "Centre of mass of link 1's end body relative to the far end (DH frame 1 origin), z, link 1's joint-frame axes";
  parameter Types.Inertia I_end_1_xx = 1.0214e-5 "Inertia of link 1's end body about its own centre of mass, xx, joint-frame axes";
  parameter Types.Inertia I_end_1_yy = 9.371e-6 "Inertia of link 1's end body about its own centre of mass, yy, joint-frame axes";
  parameter Types.Inertia I_end_1_zz = 1.6027e-5 "Inertia of link 1's end body about its own centre of mass, zz, joint-frame axes";
  parameter Types.Inertia I_end_1_xy = 0 "Inertia of link 1's end body about its own centre of mass, product xy (tensor element), joint-frame axes";
  parameter Types.Inertia I_end_1_xz = 0 "Inertia of link 1's end body about its own centre of mass, product xz (tensor element), joint-frame axes";
  parameter Types.Inertia I_end_1_yz = 0 "Inertia of link 1's end body about its own centre of mass, product yz (tensor element), joint-frame axes";

  parameter Types.LinearDensity rho_2 = 0.3 "Mass per length of link 2's femur brackets (30 g over L2 = 100 mm): a uniform slender rod from the joint axis (x = 0) to the far end (x = L2)";
  parameter Types.InertiaPerLength j_tube_2 = 0 "Moment of inertia of link 2's tube about its own axis (x), per metre of its length";
  parameter Types.Mass m_end_2 = 0.055 "Mass of the end body of link 2: the ankle servo, which drives the ankle at the link's far end (fixed, does not scale)";
  parameter Types.Position rc_end_2_x = -0.01 "Centre of mass of link 2's end body relative to the far end (DH frame 2 origin), x, link 2's joint-frame axes";
  parameter Types.Position rc_end_2_y = 0 "Centre of mass of link 2's end body relative to the far end (DH frame 2 origin), y, link 2's joint-frame axes";
  parameter Types.Position rc_end_2_z = 0 "Centre of mass of link 2's end body relative to the far end (DH frame 2 origin), z, link 2's joint-frame axes";
  parameter Types.Inertia I_end_2_xx = 1.0214e-5 "Inertia of link 2's end body about its own centre of mass, xx, joint-frame axes";
  parameter Types.Inertia I_end_2_yy = 1.6027e-5 "Inertia of link 2's end body about its own centre of mass, yy, joint-frame axes";
  parameter Types.Inertia I_end_2_zz = 9.371e-6 "Inertia of link 2's end body about its own centre of mass, zz, joint-frame axes";
  parameter Types.Inertia I_end_2_xy = 0 "Inertia of link 2's end body about its own centre of mass, product xy (tensor element), joint-frame axes";
  parameter Types.Inertia I_end_2_xz = 0 "Inertia of link 2's end body about its own centre of mass, product xz (tensor element), joint-frame axes";
  parameter Types.Inertia I_end_2_yz = 0 "Inertia of link 2's end body about its own centre of mass, product yz (tensor element), joint-frame axes";

  parameter Types.LinearDensity rho_3 = 0.3 "Mass per length of link 3's tibia (30 g over L3 = 100 mm): a uniform slender rod from the joint axis (x = 0) to the far end (x = L3)";
  parameter Types.InertiaPerLength j_tube_3 = 1e-5 "Moment of inertia of link 3's tube about its own axis (x), per metre of its length";
  parameter Types.Mass m_end_3 = 0.005 "Mass of the end body of link 3: the rubber foot at the tip (fixed, does not scale)";
  parameter Types.Position rc_end_3_x = 0 "Centre of mass of link 3's end body relative to the far end (DH frame 3 origin), x, link 3's joint-frame axes";
  parameter Types.Position rc_end_3_y = 0 "Centre of mass of link 3's end body relative to the far end (DH frame 3 origin), y, link 3's joint-frame axes";
  parameter Types.Position rc_end_3_z = 0 "Centre of mass of link 3's end body relative to the far end (DH frame 3 origin), z, link 3's joint-frame axes";
  parameter Types.Inertia I_end_3_xx = 0 "Inertia of link 3's end body about its own centre of mass, xx, joint-frame axes";
  parameter Types.Inertia I_end_3_yy = 0 "Inertia of link 3's end body about its own centre of mass, yy, joint-frame axes";
  parameter Types.Inertia I_end_3_zz = 0 "Inertia of link 3's end body about its own centre of mass, zz, joint-frame axes";
  parameter Types.Inertia I_end_3_xy = 0 "Inertia of link 3's end body about its own centre of mass, product xy (tensor element), joint-frame axes";
  parameter Types.Inertia I_end_3_xz = 0 "Inertia of link 3's end body about its own centre of mass, product xz (tensor element), joint-frame axes";
  parameter Types.Inertia I_end_3_yz = 0 "Inertia of link 3's end body about its own centre of mass, product yz (tensor element), joint-frame axes";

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
  input Types.Force f_foot_x(start = 0) "Force of the ground on the foot (frame 3 origin), x, resolved in the base frame 0; 0 while the foot is in the air";
  input Types.Force f_foot_y(start = 0) "Force of the ground on the foot (frame 3 origin), y, resolved in the base frame 0; 0 while the foot is in the air";
  input Types.Force f_foot_z(start = 0) "Force of the ground on the foot (frame 3 origin), z, resolved in the base frame 0; 0 while the foot is in the air";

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
  LinearSolve3 fd "Forward dynamics: joint accelerations = M^-1 (tau - friction - h + J_v^T f), explicitly";

  Types.Mass m_1 "Mass of link 1: tube rho_1 L1 plus end body m_end_1 (computed; read after initialisation)";
  Types.Position rc_1_x "Centre of mass of link 1, x in its joint frame (computed from tube and end body; read after initialisation)";
  Types.Position rc_1_y "Centre of mass of link 1, y in its joint frame (computed from tube and end body; read after initialisation)";
  Types.Position rc_1_z "Centre of mass of link 1, z in its joint frame (computed from tube and end body; read after initialisation)";
  Types.Inertia I_1_xx "Inertia of link 1 about its centre of mass, xx, joint-frame axes (computed; read after initialisation)";
  Types.Inertia I_1_yy "Inertia of link 1 about its centre of mass, yy, joint-frame axes (computed; read after initialisation)";
  Types.Inertia I_1_zz "Inertia of link 1 about its centre of mass, zz, joint-frame axes (computed; read after initialisation)";
  Types.Inertia I_1_xy "Inertia of link 1 about its centre of mass, product xy (tensor element), joint-frame axes (computed; read after initialisation)";
  Types.Inertia I_1_xz "Inertia of link 1 about its centre of mass, product xz (tensor element), joint-frame axes (computed; read after initialisation)";
  Types.Inertia I_1_yz "Inertia of link 1 about its centre of mass, product yz (tensor element), joint-frame axes (computed; read after initialisation)";
  Types.Position dt_1[3] "Centre of link 1's tube minus the link's centre of mass, joint-frame axes";
  Types.Position de_1[3] "Centre of mass of link 1's end body minus the link's centre of mass, joint-frame axes";
  Types.Mass m_2 "Mass of link 2: tube rho_2 L2 plus end body m_end_2 (computed; read after initialisation)";
  Types.Position rc_2_x "Centre of mass of link 2, x in its joint frame (computed from tube and end body; read after initialisation)";
  Types.Position rc_2_y "Centre of mass of link 2, y in its joint frame (computed from tube and end body; read after initialisation)";
  Types.Position rc_2_z "Centre of mass of link 2, z in its joint frame (computed from tube and end body; read after initialisation)";
  Types.Inertia I_2_xx "Inertia of link 2 about its centre of mass, xx, joint-frame axes (computed; read after initialisation)";
  Types.Inertia I_2_yy "Inertia of link 2 about its centre of mass, yy, joint-frame axes (computed; read after initialisation)";
  Types.Inertia I_2_zz "Inertia of link 2 about its centre of mass, zz, joint-frame axes (computed; read after initialisation)";
  Types.Inertia I_2_xy "Inertia of link 2 about its centre of mass, product xy (tensor element), joint-frame axes (computed; read after initialisation)";
  Types.Inertia I_2_xz "Inertia of link 2 about its centre of mass, product xz (tensor element), joint-frame axes (computed; read after initialisation)";
  Types.Inertia I_2_yz "Inertia of link 2 about its centre of mass, product yz (tensor element), joint-frame axes (computed; read after initialisation)";
  Types.Position dt_2[3] "Centre of link 2's tube minus the link's centre of mass, joint-frame axes";
  Types.Position de_2[3] "Centre of mass of link 2's end body minus the link's centre of mass, joint-frame axes";
  Types.Mass m_3 "Mass of link 3: tube rho_3 L3 plus end body m_end_3 (computed; read after initialisation)";
  Types.Position rc_3_x "Centre of mass of link 3, x in its joint frame (computed from tube and end body; read after initialisation)";
  Types.Position rc_3_y "Centre of mass of link 3, y in its joint frame (computed from tube and end body; read after initialisation)";
  Types.Position rc_3_z "Centre of mass of link 3, z in its joint frame (computed from tube and end body; read after initialisation)";
  Types.Inertia I_3_xx "Inertia of link 3 about its centre of mass, xx, joint-frame axes (computed; read after initialisation)";
  Types.Inertia I_3_yy "Inertia of link 3 about its centre of mass, yy, joint-frame axes (computed; read after initialisation)";
  Types.Inertia I_3_zz "Inertia of link 3 about its centre of mass, zz, joint-frame axes (computed; read after initialisation)";
  Types.Inertia I_3_xy "Inertia of link 3 about its centre of mass, product xy (tensor element), joint-frame axes (computed; read after initialisation)";
  Types.Inertia I_3_xz "Inertia of link 3 about its centre of mass, product xz (tensor element), joint-frame axes (computed; read after initialisation)";
  Types.Inertia I_3_yz "Inertia of link 3 about its centre of mass, product yz (tensor element), joint-frame axes (computed; read after initialisation)";
  Types.Position dt_3[3] "Centre of link 3's tube minus the link's centre of mass, joint-frame axes";
  Types.Position de_3[3] "Centre of mass of link 3's end body minus the link's centre of mass, joint-frame axes";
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
  Types.Position jf_1[3] "Velocity of the foot (frame 3 origin) per unit speed of joint 1 (Jacobian column of J_v, m/rad), resolved in the base frame";
  Types.Position jf_2[3] "Velocity of the foot (frame 3 origin) per unit speed of joint 2 (Jacobian column of J_v, m/rad), resolved in the base frame";
  Types.Position jf_3[3] "Velocity of the foot (frame 3 origin) per unit speed of joint 3 (Jacobian column of J_v, m/rad), resolved in the base frame";
  Types.Torque tau_f[3] "Generalised forces of the foot force, J_v(q)^T f, one per joint";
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

  // Link bodies from their constituents (rule in the Documentation): a uniform slender tube
  // from the joint axis to the far end, whose mass and inertia scale with the link length,
  // and an end body fixed relative to the far end. Written as equations, not as bound
  // parameters: rumoca 0.9.20 evaluates parameter bindings when the FMU is generated.
  m_1 = rho_1 * L1 + m_end_1;
  rc_1_x = (rho_1 * L1 * L1 / 2 + m_end_1 * (L1 + rc_end_1_x)) / m_1;
  rc_1_y = m_end_1 * rc_end_1_y / m_1;
  rc_1_z = m_end_1 * rc_end_1_z / m_1;
  dt_1 = {L1 / 2 - rc_1_x, -rc_1_y, -rc_1_z};
  de_1 = {L1 + rc_end_1_x - rc_1_x, rc_end_1_y - rc_1_y, rc_end_1_z - rc_1_z};
  I_1_xx = j_tube_1 * L1 + rho_1 * L1 * (dt_1[2] * dt_1[2] + dt_1[3] * dt_1[3]) + I_end_1_xx + m_end_1 * (de_1[2] * de_1[2] + de_1[3] * de_1[3]);
  I_1_yy = rho_1 * L1 * L1 * L1 / 12 + rho_1 * L1 * (dt_1[1] * dt_1[1] + dt_1[3] * dt_1[3]) + I_end_1_yy + m_end_1 * (de_1[1] * de_1[1] + de_1[3] * de_1[3]);
  I_1_zz = rho_1 * L1 * L1 * L1 / 12 + rho_1 * L1 * (dt_1[1] * dt_1[1] + dt_1[2] * dt_1[2]) + I_end_1_zz + m_end_1 * (de_1[1] * de_1[1] + de_1[2] * de_1[2]);
  I_1_xy = I_end_1_xy - rho_1 * L1 * dt_1[1] * dt_1[2] - m_end_1 * de_1[1] * de_1[2];
  I_1_xz = I_end_1_xz - rho_1 * L1 * dt_1[1] * dt_1[3] - m_end_1 * de_1[1] * de_1[3];
  I_1_yz = I_end_1_yz - rho_1 * L1 * dt_1[2] * dt_1[3] - m_end_1 * de_1[2] * de_1[3];
  m_2 = rho_2 * L2 + m_end_2;
  rc_2_x = (rho_2 * L2 * L2 / 2 + m_end_2 * (L2 + rc_end_2_x)) / m_2;
  rc_2_y = m_end_2 * rc_end_2_y / m_2;
  rc_2_z = m_end_2 * rc_end_2_z / m_2;
  dt_2 = {L2 / 2 - rc_2_x, -rc_2_y, -rc_2_z};
  de_2 = {L2 + rc_end_2_x - rc_2_x, rc_end_2_y - rc_2_y, rc_end_2_z - rc_2_z};
  I_2_xx = j_tube_2 * L2 + rho_2 * L2 * (dt_2[2] * dt_2[2] + dt_2[3] * dt_2[3]) + I_end_2_xx + m_end_2 * (de_2[2] * de_2[2] + de_2[3] * de_2[3]);
  I_2_yy = rho_2 * L2 * L2 * L2 / 12 + rho_2 * L2 * (dt_2[1] * dt_2[1] + dt_2[3] * dt_2[3]) + I_end_2_yy + m_end_2 * (de_2[1] * de_2[1] + de_2[3] * de_2[3]);
  I_2_zz = rho_2 * L2 * L2 * L2 / 12 + rho_2 * L2 * (dt_2[1] * dt_2[1] + dt_2[2] * dt_2[2]) + I_end_2_zz + m_end_2 * (de_2[1] * de_2[1] + de_2[2] * de_2[2]);
  I_2_xy = I_end_2_xy - rho_2 * L2 * dt_2[1] * dt_2[2] - m_end_2 * de_2[1] * de_2[2];
  I_2_xz = I_end_2_xz - rho_2 * L2 * dt_2[1] * dt_2[3] - m_end_2 * de_2[1] * de_2[3];
  I_2_yz = I_end_2_yz - rho_2 * L2 * dt_2[2] * dt_2[3] - m_end_2 * de_2[2] * de_2[3];
  m_3 = rho_3 * L3 + m_end_3;
  rc_3_x = (rho_3 * L3 * L3 / 2 + m_end_3 * (L3 + rc_end_3_x)) / m_3;
  rc_3_y = m_end_3 * rc_end_3_y / m_3;
  rc_3_z = m_end_3 * rc_end_3_z / m_3;
  dt_3 = {L3 / 2 - rc_3_x, -rc_3_y, -rc_3_z};
  de_3 = {L3 + rc_end_3_x - rc_3_x, rc_end_3_y - rc_3_y, rc_end_3_z - rc_3_z};
  I_3_xx = j_tube_3 * L3 + rho_3 * L3 * (dt_3[2] * dt_3[2] + dt_3[3] * dt_3[3]) + I_end_3_xx + m_end_3 * (de_3[2] * de_3[2] + de_3[3] * de_3[3]);
  I_3_yy = rho_3 * L3 * L3 * L3 / 12 + rho_3 * L3 * (dt_3[1] * dt_3[1] + dt_3[3] * dt_3[3]) + I_end_3_yy + m_end_3 * (de_3[1] * de_3[1] + de_3[3] * de_3[3]);
  I_3_zz = rho_3 * L3 * L3 * L3 / 12 + rho_3 * L3 * (dt_3[1] * dt_3[1] + dt_3[2] * dt_3[2]) + I_end_3_zz + m_end_3 * (de_3[1] * de_3[1] + de_3[2] * de_3[2]);
  I_3_xy = I_end_3_xy - rho_3 * L3 * dt_3[1] * dt_3[2] - m_end_3 * de_3[1] * de_3[2];
  I_3_xz = I_end_3_xz - rho_3 * L3 * dt_3[1] * dt_3[3] - m_end_3 * de_3[1] * de_3[3];
  I_3_yz = I_end_3_yz - rho_3 * L3 * dt_3[2] * dt_3[3] - m_end_3 * de_3[2] * de_3[3];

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

  // Foot force: joint j moves the foot at e_j x (p_foot - o_j) per unit speed, so the
  // ground's force f on the foot does the generalised work J_v(q)^T f.
  jf_1 = cross(e_1, link3.frame_b.r_0 - hip.frame_a.r_0);
  jf_2 = cross(e_2, link3.frame_b.r_0 - knee.frame_a.r_0);
  jf_3 = cross(e_3, link3.frame_b.r_0 - ankle.frame_a.r_0);
  tau_f[1] = jf_1 * {f_foot_x, f_foot_y, f_foot_z};
  tau_f[2] = jf_2 * {f_foot_x, f_foot_y, f_foot_z};
  tau_f[3] = jf_3 * {f_foot_x, f_foot_y, f_foot_z};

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

  // Forward dynamics in explicit form: M qdd = tau - b qd - h + J_v^T f, solved by Cramer's rule.
  fd.A = M;
  fd.b = {hip_servo.tau - hip_servo.tau_friction - h[1] + tau_f[1], knee_servo.tau - knee_servo.tau_friction - h[2] + tau_f[2], ankle_servo.tau - ankle_servo.tau_friction - h[3] + tau_f[3]};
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
<code>sat_i</code> and the static gravity torques <code>tau_grav_i</code>
(gravity alone, <code>g(q)</code>).</p>
<h4>Foot force</h4>
<p>Inputs <code>f_foot_x</code>, <code>f_foot_y</code>, <code>f_foot_z</code>
(N, start 0): the force of the ground on the foot point (the origin of frame
3), resolved in the base frame 0. Ground contact itself is not modelled:
whoever runs the leg (the master, from the robot's weight) sets the force; 0
is a foot in the air, and with 0 the leg is exactly the free leg. The force
does the generalised work <code>J_v(q)^T f</code>, where the columns of
<code>J_v</code> are <code>e_j x (p_foot - o_j)</code> (locals
<code>jf_j</code>, torques <code>tau_f</code>). At rest the servos must hold
<code>g(q) - J_v(q)^T f</code>. The interface stays scalar (an importer such as
Ecos reads FMI 3 arrays as 0). A non-finite force (NaN, inf) is accepted
by <code>fmi3SetFloat64</code>, but the next evaluation fails:
<code>fmi3DoStep</code>, <code>fmi3GetFloat64</code> and the Model Exchange
derivatives return <code>fmi3Error</code> (rumoca's generated code flags any
non-finite equation value), so a run stops instead of returning NaN.</p>
<p>Equations of motion <code>M(q) qdd + h(q, qd) = tau - b qd + J_v(q)^T f</code>, with
<code>M</code> and <code>h</code> assembled from the bodies' centre-of-mass
Jacobians and their Newton-Euler loads at zero joint acceleration, and
solved explicitly (<code>LinearSolve3</code>).</p>
<h4>Link bodies: they follow the link lengths</h4>
<p>Each link i is two parts, both given in its joint frame
(<code>DHLink.frame_a</code>: x along the link, z along the axis of the joint
that turns the link):</p>
<ul>
<li>a <b>tube</b> (brackets, tibia) that scales with the link length: a
uniform slender rod from the joint axis (x = 0) to the far end (x = L_i), of
mass <code>rho_i L_i</code>, centre <code>(L_i/2, 0, 0)</code>, inertia
about its centre <code>diag(j_tube_i L_i, rho_i L_i^3/12, rho_i L_i^3/12)</code>;</li>
<li>an <b>end body</b> that does not scale: the servo the link carries to the
next joint (knee servo on link 1, ankle servo on link 2) or the foot (link 3),
mass <code>m_end_i</code>, centre of mass <code>rc_end_i_x/y/z</code>
relative to the link's far end (the DH frame i origin, so it moves with the
joint it sits at), inertia <code>I_end_i_xx..yz</code> about its own centre
of mass.</li>
</ul>
<p>The link's mass <code>m_i</code>, centre of mass <code>rc_i_x/y/z</code> and
inertia about that centre <code>I_i_xx..I_i_yz</code> (tensor elements,
products <code>-sum m x y</code>) are the sum of the two parts by the parallel
axis theorem. They are computed in equations, not bound parameters (rumoca
0.9.20 would freeze a binding when the FMU is generated), so they are
<b>local variables</b>: set the constituents (and <code>L1..L3</code>) before
initialisation and read <code>m_i</code>, <code>rc_i_*</code>,
<code>I_i_*</code> with <code>fmi3GetFloat64</code> after
<code>fmi3ExitInitializationMode</code> (for example
<code>cosim.fmu.CoSimulationFMU(path, start_values).get([\"m_1\", ...])</code>).
They have no start value in the modelDescription.</p>
<h4>Default parameters: where the numbers come from</h4>
<ul>
<li>Servos: a standard-size metal-gear hobby servo of the TowerPro MG996R
class, as on many 3-DOF hexapods with 100 mm femur and tibia: 55 g, case
40.7 x 19.7 x 42.9 mm, stall torque 11 kgf.cm = 1.08 N.m and no-load speed
0.14 s/60 deg = 7.48 rad/s at 6 V (data sheet). The hip servo sits on the
body and does not move; the knee servo is carried by link 1 and the ankle
servo by link 2, each centred 10 mm before the joint it drives
(<code>rc_end_1_x = rc_end_2_x = -0.01</code>), its inertia that of a
uniform box of the case's size with the shaft along the driven joint's axis
(y of link 1's joint frame, z of link 2's): <code>I_end_1 = diag(1.0214e-5,
9.371e-6, 1.6027e-5)</code>, <code>I_end_2 = diag(1.0214e-5, 1.6027e-5,
9.371e-6)</code> kg.m2.</li>
<li>Friction <code>b = 1.08 / 7.48 = 0.144 N.m.s/rad</code>, so that a servo
at its stall torque cannot run faster than its rated no-load speed.</li>
<li>Rotor inertia 5e-8 kg.m2 (a 130-size brushed motor rotor) and gear
ratio 170 (a ~12 000 rpm motor over the 71 rpm output): estimates, not
data-sheet values; together 1.4e-3 kg.m2 at each joint, as much as the
links themselves.</li>
<li>Tubes: link 1's aluminium coxa bracket 20 g over 50 mm
(<code>rho_1 = 0.4 kg/m</code>), link 2's femur brackets 30 g over 100 mm
(<code>rho_2 = 0.3 kg/m</code>), link 3's tibia 30 g over 100 mm
(<code>rho_3 = 0.3 kg/m</code>); slender (<code>j_tube_1 = j_tube_2 = 0</code>)
except the tibia, whose width gives 1e-6 kg.m2 about its axis at 100 mm
(<code>j_tube_3 = 1e-5 kg.m</code>). Foot: 5 g point mass at the tip
(<code>m_end_3 = 0.005</code>).</li>
<li>At the default lengths this gives link masses 75, 85 and 35 g, centres
of mass at x = 36.0, 75.88 and 57.14 mm and inertias
<code>I_1 = diag(1.0214, 1.6838, 2.3494)e-5</code>,
<code>I_2 = diag(1.0214, 7.2086, 6.5430)e-5</code>,
<code>I_3 = diag(0.1, 3.5714, 3.5714)e-5</code> kg.m2. The previous release
took these as fixed parameters rounded to three digits (CoM x 36, 75.9, 57.1
mm; inertias 1.02, 1.68, 2.35 / 1.02, 7.21, 6.54 / 0.1, 3.57, 3.57 e-5): the
masses are the same, the centres of mass differ by at most 0.08 % and the
inertias by at most 0.22 %.</li>
<li>Speed loop: <code>K_p = 0.5 N.m.s/rad</code>, <code>K_i = 40 N.m/rad</code>,
<code>T_aw = 20 ms</code>: with about 3e-3 kg.m2 at the joint this is a
nearly critically damped loop at about 120 rad/s.</li>
</ul>
<p>Initial angles: the start values of
<code>hip.phi</code>, <code>knee.phi</code>, <code>ankle.phi</code> (90, 50,
90 deg); initial speeds: <code>hip.w</code>, <code>knee.w</code>,
<code>ankle.w</code> (0).</p>
</html>"));
end LegDynamic;
