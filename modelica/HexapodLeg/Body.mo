within HexapodLeg;
model Body "Rigid body fixed in a link's joint frame: mass, centre of mass, inertia tensor and its inertial load"
  Types.Mass m "Mass of the body (bound by the enclosing model to its parameter)";
  Types.Position r_cm_a[3] "Vector from the origin of frame_a to the centre of mass, resolved in frame_a (bound by the enclosing model)";
  Types.Inertia I_a[3, 3] "Inertia tensor about the centre of mass, resolved in frame_a (bound by the enclosing model)";
  Frame frame_a "Frame the body is fixed in: the link's joint frame (DHLink.frame_a, after Rot_z(theta_i))";
  Types.AngularVelocity w[3] "Angular velocity of the body, resolved in the base frame";
  Types.AngularAcceleration dw[3] "Angular acceleration of the body at zero joint accelerations, resolved in the base frame";
  Types.Acceleration a_a[3] "Acceleration of the origin of frame_a at zero joint accelerations, plus g upwards, resolved in the base frame";
  Types.Position r_cm[3] "Position of the centre of mass, resolved in the base frame";
  Types.Inertia I[3, 3] "Inertia tensor about the centre of mass, resolved in the base frame";
  Types.Force f[3] "Mass times the centre-of-mass acceleration at zero joint accelerations, weight included, resolved in the base frame";
  Types.Torque t[3] "Rate of the angular momentum about the centre of mass at zero joint accelerations, resolved in the base frame";
equation
  r_cm = frame_a.r_0 + frame_a.R * r_cm_a;
  I = frame_a.R * I_a * transpose(frame_a.R);
  f = m * (a_a + cross(dw, r_cm - frame_a.r_0) + cross(w, cross(w, r_cm - frame_a.r_0)));
  t = I * dw + cross(w, I * w);
  annotation (Documentation(info = "<html>
<p>The Newton-Euler load of one rigid body with the joint accelerations
set to zero: <code>f = m a_cm</code> and <code>t = I dw + w x (I w)</code>,
where gravity enters as an upward acceleration g of the base (the usual
trick of the recursive Newton-Euler algorithm). Projected on the joint axes
through the body's Jacobian these give the bias torques h(q, qd) of the leg;
<code>m</code>, <code>r_cm</code> and <code>I</code> give its mass matrix.</p>
<p>The mass properties are variables bound by equations in the enclosing
model (<code>body1.m = m_1</code>), not parameters with modifiers: rumoca
0.9.20 evaluates a modifier such as <code>body1(m = m_1)</code> once, when
the FMU is generated, so setting <code>m_1</code> later would not reach the
body.</p>
</html>"));
end Body;
