within HexapodLeg;
block Controller "The study's open-loop inverse-Jacobian velocity controller: joint speeds qdot_cmd = J_v(q)^-1 xdot_d, in closed form"
  parameter Types.Length L1 = 0.05 "Length of link 1 (hip axis to knee axis), DH a_1; must equal the leg's";
  parameter Types.Length L2 = 0.10 "Length of link 2 (knee axis to ankle axis), DH a_2; must equal the leg's";
  parameter Types.Length L3 = 0.10 "Length of link 3 (ankle axis to foot tip), DH a_3; must equal the leg's";

  input Types.Angle q_1(start = 1.5707963267948966) "Sensed hip joint angle theta_1";
  input Types.Angle q_2(start = 0.8726646259971648) "Sensed knee joint angle theta_2";
  input Types.Angle q_3(start = 1.5707963267948966) "Sensed ankle joint angle theta_3";
  input Real foot_vx_des(start = 0, final quantity = "Velocity", final unit = "m/s") "Desired foot velocity, x, resolved in the base frame";
  input Real foot_vy_des(start = 0, final quantity = "Velocity", final unit = "m/s") "Desired foot velocity, y, resolved in the base frame";
  input Real foot_vz_des(start = 0, final quantity = "Velocity", final unit = "m/s") "Desired foot velocity, z, resolved in the base frame";

  output Types.AngularVelocity qdot_cmd_1 "Hip joint speed command d(theta_1)/dt";
  output Types.AngularVelocity qdot_cmd_2 "Knee joint speed command d(theta_2)/dt";
  output Types.AngularVelocity qdot_cmd_3 "Ankle joint speed command d(theta_3)/dt";
  output Real det_Jv(final quantity = "Volume", final unit = "m3") "det J_v = L2 L3 sin(theta_3) (L1 + L2 cos theta_2 + L3 cos(theta_2 + theta_3)); the commands grow without bound as it nears 0";

protected
  Types.Position reach "Horizontal distance of the foot from the hip axis, L1 + L2 cos theta_2 + L3 cos(theta_2 + theta_3)";
  Types.Position height "L2 sin theta_2 + L3 sin(theta_2 + theta_3): minus the foot's height below the hip";
  Real v_radial(final unit = "m/s") "Desired foot velocity along the leg's horizontal direction, the unit vector (cos theta_1, sin theta_1, 0) of the base frame";
  Real v_tangential(final unit = "m/s") "Desired foot velocity across the leg's plane, along the unit vector (-sin theta_1, cos theta_1, 0) of the base frame";
  Real det_plane(final unit = "m2") "Determinant of the knee-ankle 2x2 block in the leg's plane, -L2 L3 sin theta_3";
equation
  reach = L1 + L2 * cos(q_2) + L3 * cos(q_2 + q_3);
  height = L2 * sin(q_2) + L3 * sin(q_2 + q_3);
  v_radial = cos(q_1) * foot_vx_des + sin(q_1) * foot_vy_des;
  v_tangential = -sin(q_1) * foot_vx_des + cos(q_1) * foot_vy_des;
  det_plane = -L2 * L3 * sin(q_3);
  // J_v maps qdot to (v_tangential, v_radial, v_z) as
  //   v_tangential = reach qdot_1
  //   v_radial = -height qdot_2 - L3 sin(q_2 + q_3) qdot_3
  //   v_z = -(L2 cos q_2 + L3 cos(q_2 + q_3)) qdot_2 - L3 cos(q_2 + q_3) qdot_3
  // so the 3x3 solve splits into one division and a 2x2 adjugate solve (Cramer's rule):
  // explicit assignments, because rumoca 0.9.20 miscompiles implicit linear systems.
  qdot_cmd_1 = v_tangential / reach;
  qdot_cmd_2 = (-L3 * cos(q_2 + q_3) * v_radial + L3 * sin(q_2 + q_3) * foot_vz_des) / det_plane;
  qdot_cmd_3 = (-height * foot_vz_des + (L2 * cos(q_2) + L3 * cos(q_2 + q_3)) * v_radial) / det_plane;
  det_Jv = L2 * L3 * sin(q_3) * reach;
  annotation (
    experiment(StartTime = 0, StopTime = 2, Interval = 0.001),
    Documentation(info = "<html>
<p>The study's velocity controller: the joint speeds that move the foot at
the desired velocity <code>xdot_d</code>, <code>qdot = J_v(q)^-1 xdot_d</code>,
with <code>J_v</code> the linear part of the leg's Jacobian in the base frame
(DH rows of <code>Leg</code>). It is open loop: the foot position is not fed
back, so the sensed joint angles are its only measurement.</p>
<p>The inverse is written in closed form: resolved along the leg's horizontal
direction, <code>J_v</code> is block diagonal (the hip speed alone moves the
foot across the leg's plane; knee and ankle speeds move it in the plane), so
the solve is one division by <code>reach</code> and a 2x2 Cramer solve with
determinant <code>-L2 L3 sin(theta_3)</code>. At a singular configuration
(foot on the hip axis, <code>reach = 0</code>; leg stretched or folded flat,
<code>sin(theta_3) = 0</code>) the commands are unbounded: watch
<code>det_Jv</code>. The link lengths are used directly in the equations (not
through modifiers), so setting them in the FMU takes effect.</p>
</html>"));
end Controller;
