within HexapodLeg;
model Revolute "Ideal revolute joint about the z axis of frame_a (DH Rot_z(theta)): its angle integrates its speed"
  Frame frame_a "Frame i-1, on the preceding link";
  Frame frame_b "Frame i-1 turned by phi about its z axis";
  Types.Angle phi(start = 0, fixed = true) "Joint angle theta_i: rotation of frame_b relative to frame_a about z";
  Types.AngularVelocity w "Joint speed d(phi)/dt: imposed by the speed command in Leg, a state of the dynamics in LegDynamic";
equation
  der(phi) = w;
  frame_b.r_0 = frame_a.r_0;
  frame_b.R = frame_a.R * {{cos(phi), -sin(phi), 0}, {sin(phi), cos(phi), 0}, {0, 0, 1}};
  annotation (Documentation(info = "<html>
<p>The joint angle integrates the joint speed <code>w</code>. In
<code>Leg</code> the speed is the command, so the joint follows it exactly, as
a Simscape joint with motion actuation does; in <code>LegDynamic</code> it is
a state of the equations of motion (start value by name, e.g.
<code>hip.w</code>). Set the initial angle through the start value of
<code>phi</code> (by its instance name, e.g. <code>hip.phi</code>) before
initialisation: a parameter-bound start value would be frozen by rumoca.</p>
</html>"));
end Revolute;
