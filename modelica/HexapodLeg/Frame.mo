within HexapodLeg;
connector Frame "Coordinate frame: origin and orientation, resolved in the base frame"
  Types.Position r_0[3] "Origin of the frame, resolved in the base frame";
  Real R[3, 3](each final unit = "1") "Orientation: columns are the frame's x, y, z axes resolved in the base frame";
  annotation (Documentation(info = "<html><p>A frame carries no force or torque: the kinematic leg is driven by motion, not by effort.</p></html>"));
end Frame;
