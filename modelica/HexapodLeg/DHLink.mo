within HexapodLeg;
model DHLink "Rigid link of one DH row: Trans_x(a) Rot_x(alpha) from frame_a to frame_b"
  Types.Length a "Link length a_i, along the x axis of frame_a (bound by the enclosing model to its length parameter)";
  parameter Types.Angle alpha "Link twist alpha_i, about the x axis of frame_a";
  Frame frame_a "Frame at the joint end of the link (after Rot_z(theta_i))";
  Frame frame_b "DH frame i at the far end of the link";
equation
  frame_b.r_0 = frame_a.r_0 + a * {frame_a.R[1, 1], frame_a.R[2, 1], frame_a.R[3, 1]};
  frame_b.R = frame_a.R * {{1, 0, 0}, {0, cos(alpha), -sin(alpha)}, {0, sin(alpha), cos(alpha)}};
  annotation (Documentation(info = "<html>
<p>The DH offset d_i is zero for every row of this leg, so it is not modelled.</p>
<p><code>a</code> is a variable, not a parameter, and the enclosing model
binds it with an equation (<code>link1.a = L1</code>): rumoca 0.9.20
evaluates a parameter binding such as <code>link1(a = L1)</code> once, at
instantiation, so setting <code>L1</code> in the FMU afterwards would not
reach the link.</p>
</html>"));
end DHLink;
