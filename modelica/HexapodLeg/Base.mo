within HexapodLeg;
model Base "Base frame 0, fixed on the robot body (the body is still, aligned with the ground frame)"
  Frame frame_b "Base frame 0";
equation
  frame_b.r_0 = {0, 0, 0};
  // Written out: rumoca 0.9.20 emits identity(3) as an undefined eye(3).
  frame_b.R = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  annotation (Documentation(info = "<html><p>The study keeps the body still, with the orientation of the ground frame.</p></html>"));
end Base;
