within;
package HexapodLeg "Three-joint hexapod leg of the study: DH frames, links and joints, in SI units"
  annotation (version = "0.2.0", Documentation(info = "<html>
<p>The leg of the hexapod study (hip, knee and ankle revolute joints;
L1 = 50 mm, L2 = 100 mm, L3 = 100 mm), modelled as a chain of frames:
a fixed base frame on the robot body, one revolute joint per DH row that
turns about the z axis of its frame, and one rigid link per DH row that
carries the next frame by <code>Trans_x(a) Rot_x(alpha)</code>.</p>
<p>Every frame is an origin <code>r_0</code> and an orientation
<code>R</code> (its axes as columns), both resolved in the base frame.
Frames are joined by written-out equations rather than
<code>connect()</code>, because rumoca 0.9.20's FMI 3 export drops array
members of connected connectors. <code>UsersGuide</code> lists every such
rumoca 0.9.20 workaround and the construct a standard tool would use.</p>
</html>"));
end HexapodLeg;
