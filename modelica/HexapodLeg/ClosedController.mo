within HexapodLeg;
block ClosedController "Closed-loop resolved-rate leg controller: qdot_cmd = J_v(q)^-1 (xdot_d + K (x_d - x)), damped near singular configurations and scaled to the joint speed limit"
  parameter Types.Length L1 = 0.05 "Length of link 1 (hip axis to knee axis), DH a_1; must equal the leg's";
  parameter Types.Length L2 = 0.10 "Length of link 2 (knee axis to ankle axis), DH a_2; must equal the leg's";
  parameter Types.Length L3 = 0.10 "Length of link 3 (ankle axis to foot tip), DH a_3; must equal the leg's";
  parameter Real K(final unit = "1/s", min = 0) = 25 "Task-space feedback gain on the foot position error (the same on x, y, z); K h < 2 for a stable sampled loop";
  parameter Real sigma_0(final unit = "m/rad", min = 0) = 0.01 "Smallest singular value of J_v below which damping starts";
  parameter Real lambda_max(final unit = "m/rad", min = 0) = 0.005 "Damping at a singular configuration; must be below sigma_0";
  parameter Types.AngularVelocity speed_limit(min = 0) = 5 "Largest joint speed magnitude (every joint); a faster command is scaled down as a whole vector";

  input Types.Angle q_1(start = 1.5707963267948966) "Sensed hip joint angle theta_1";
  input Types.Angle q_2(start = 0.8726646259971648) "Sensed knee joint angle theta_2";
  input Types.Angle q_3(start = 1.5707963267948966) "Sensed ankle joint angle theta_3";
  input Types.Position foot_x(start = 0) "Sensed foot position, x, resolved in the base frame";
  input Types.Position foot_y(start = 0.037674316656756135) "Sensed foot position, y, resolved in the base frame";
  input Types.Position foot_z(start = -0.14088320528055176) "Sensed foot position, z, resolved in the base frame";
  input Types.Position foot_x_des(start = 0) "Desired foot position, x, resolved in the base frame";
  input Types.Position foot_y_des(start = 0.037674316656756135) "Desired foot position, y, resolved in the base frame";
  input Types.Position foot_z_des(start = -0.14088320528055176) "Desired foot position, z, resolved in the base frame";
  input Real foot_vx_des(start = 0, final quantity = "Velocity", final unit = "m/s") "Desired foot velocity over the coming step, x, resolved in the base frame";
  input Real foot_vy_des(start = 0, final quantity = "Velocity", final unit = "m/s") "Desired foot velocity over the coming step, y, resolved in the base frame";
  input Real foot_vz_des(start = 0, final quantity = "Velocity", final unit = "m/s") "Desired foot velocity over the coming step, z, resolved in the base frame";

  output Types.AngularVelocity qdot_cmd_1 "Hip joint speed command d(theta_1)/dt";
  output Types.AngularVelocity qdot_cmd_2 "Knee joint speed command d(theta_2)/dt";
  output Types.AngularVelocity qdot_cmd_3 "Ankle joint speed command d(theta_3)/dt";
  output Real sigma_min(final unit = "m/rad") "Smallest singular value of J_v, min(|reach|, sigma_min of the knee-ankle block): the distance to a singular configuration";
  output Real damping(final unit = "m/rad") "Damping lambda in use: 0 for sigma_min >= sigma_0, lambda_max sqrt(1 - (sigma_min / sigma_0)^2) below";
  output Types.Ratio speed_scale "Factor applied to the whole command to keep every joint within speed_limit (1: not limited)";

protected
  Real v_x(final unit = "m/s") "Task-space command xdot_d + K (x_d - x), x, base frame";
  Real v_y(final unit = "m/s") "Task-space command xdot_d + K (x_d - x), y, base frame";
  Real v_z(final unit = "m/s") "Task-space command xdot_d + K (x_d - x), z, base frame";
  Real w_t(final unit = "m/s") "The command across the leg's plane, along (-sin theta_1, cos theta_1, 0)";
  Real w_r(final unit = "m/s") "The command along the leg's horizontal direction (cos theta_1, sin theta_1, 0)";
  Types.Position reach "Horizontal distance of the foot from the hip axis, L1 + L2 cos theta_2 + L3 cos(theta_2 + theta_3)";
  Real a(final unit = "m/rad") "Knee-ankle block of J_v, row radial, column knee: -(L2 sin theta_2 + L3 sin(theta_2 + theta_3))";
  Real b(final unit = "m/rad") "Knee-ankle block of J_v, row radial, column ankle: -L3 sin(theta_2 + theta_3)";
  Real c(final unit = "m/rad") "Knee-ankle block of J_v, row vertical, column knee: -(L2 cos theta_2 + L3 cos(theta_2 + theta_3))";
  Real d(final unit = "m/rad") "Knee-ankle block of J_v, row vertical, column ankle: -L3 cos(theta_2 + theta_3)";
  Real det_a(final unit = "m2/rad2") "Determinant of the knee-ankle block, a d - b c = -L2 L3 sin theta_3";
  Real sigma_max_a(final unit = "m/rad") "Largest singular value of the knee-ankle block (Blinn's closed form)";
  Real mu(final unit = "m2/rad2") "Damping squared, lambda^2";
  Real den(final unit = "m4/rad4") "det_a^2 + mu |A|_F^2 + mu^2: the damped 2x2 solve's denominator";
  Types.AngularVelocity u_1 "Hip speed before the speed limit";
  Types.AngularVelocity u_2 "Knee speed before the speed limit";
  Types.AngularVelocity u_3 "Ankle speed before the speed limit";
  Types.Ratio peak "Largest joint speed over the limit, max |u_j| / speed_limit";
equation
  // The feedback law of cosim.controller.resolved_rate.closed_command, without its angle-limit
  // look-ahead (see the Documentation). Written out in closed form: J_v = R(theta_1) B with B
  // block-diagonal, so the damped least squares is a scalar one and a 2x2 one.
  v_x = foot_vx_des + K * (foot_x_des - foot_x);
  v_y = foot_vy_des + K * (foot_y_des - foot_y);
  v_z = foot_vz_des + K * (foot_z_des - foot_z);
  w_t = cos(q_1) * v_y - sin(q_1) * v_x;
  w_r = cos(q_1) * v_x + sin(q_1) * v_y;
  reach = L1 + L2 * cos(q_2) + L3 * cos(q_2 + q_3);
  a = -(L2 * sin(q_2) + L3 * sin(q_2 + q_3));
  b = -L3 * sin(q_2 + q_3);
  c = -(L2 * cos(q_2) + L3 * cos(q_2 + q_3));
  d = -L3 * cos(q_2 + q_3);
  det_a = a * d - b * c;
  sigma_max_a = 0.5 * (sqrt((a + d) ^ 2 + (c - b) ^ 2) + sqrt((a - d) ^ 2 + (c + b) ^ 2));
  // noEvent: the event-generating form of these relations does not export (rumoca 0.9.20);
  // the law is evaluated at communication points only.
  sigma_min = noEvent(min(abs(reach), if sigma_max_a > 0 then abs(det_a) / sigma_max_a else 0));
  damping = noEvent(if sigma_min >= sigma_0 then 0 else lambda_max * sqrt(1 - (sigma_min / sigma_0) ^ 2));
  mu = damping * damping;
  den = det_a * det_a + mu * (a * a + b * b + c * c + d * d) + mu * mu;
  u_1 = reach * w_t / (reach * reach + mu);
  u_2 = (det_a * (d * w_r - b * v_z) + mu * (a * w_r + c * v_z)) / den;
  u_3 = (det_a * (a * v_z - c * w_r) + mu * (b * w_r + d * v_z)) / den;
  peak = noEvent(max(max(abs(u_1), abs(u_2)), abs(u_3))) / speed_limit;
  speed_scale = noEvent(if peak <= 1 then 1 else 1 / peak);
  qdot_cmd_1 = speed_scale * u_1;
  qdot_cmd_2 = speed_scale * u_2;
  qdot_cmd_3 = speed_scale * u_3;
  annotation (
    experiment(StartTime = 0, StopTime = 2, Interval = 0.001),
    Documentation(info = "<html>
<p>The closed-loop leg controller of the hexapod system: the resolved-rate
law with feedback on the sensed foot position,
<code>qdot = J_v(q)^+ (xdot_d + K (x_d - x))</code>, the law of
<code>cosim.controller.resolved_rate</code> (the Python master's default
controller) as an FMU. <code>J_v^+</code> is the damped least-squares inverse
<code>V diag(sigma / (sigma^2 + lambda^2)) U^T</code>, which is the exact
inverse <code>J_v^-1</code> while the smallest singular value
<code>sigma_min</code> stays above <code>sigma_0</code>; below it the damping
<code>lambda = lambda_max sqrt(1 - (sigma_min / sigma_0)^2)</code> bounds the
joint speeds near singular configurations. The whole command vector is then
scaled so that no joint exceeds <code>speed_limit</code> (the foot keeps its
direction and slows down).</p>
<p>Left out, compared with the Python law: the joint angle limits. The
Python controller looks one step ahead and stops a joint whose next step
<code>h qdot</code> would cross its limit exactly on it, re-solving the task
for the free joints (up to three rounds of a 1- or 2-column least-squares
solve): an iteration over changing sets of joints that this block does not
replicate. Walks planned by <code>cosim.gait.plan_walk</code> are checked
against the joint limits before they run, so the limits do not act there.
The gain is one number for the three axes (the Python law allows one per
axis), and the speed limit one for the three joints.</p>
<p>The inverse is in closed form, as in <code>Controller</code>: resolved along
the leg's horizontal direction, <code>J_v = R(theta_1) B</code> with
<code>B = [[reach, 0, 0], [0, a, b], [0, c, d]]</code>; the 2x2 block's
singular values come from Blinn's formula. Explicit assignments only, and
the link lengths, gain and limits are read in the equations themselves, so
setting them in the FMU takes effect.</p>
</html>"));
end ClosedController;
