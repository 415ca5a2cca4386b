within HexapodLeg;
package Types "SI unit types used by the leg (no Modelica Standard Library needed)"
  type Angle = Real(final quantity = "Angle", final unit = "rad", displayUnit = "deg") "Angle, in rad";
  type AngularVelocity = Real(final quantity = "AngularVelocity", final unit = "rad/s") "Angular velocity, in rad/s";
  type Length = Real(final quantity = "Length", final unit = "m", min = 0) "Length, in m";
  type Position = Real(final quantity = "Length", final unit = "m") "Position coordinate, in m";
  type Mass = Real(final quantity = "Mass", final unit = "kg", min = 0) "Mass, in kg";
  type Inertia = Real(final quantity = "MomentOfInertia", final unit = "kg.m2") "Moment or product of inertia, in kg.m2";
  type Acceleration = Real(final quantity = "Acceleration", final unit = "m/s2") "Acceleration, in m/s2";
  type AngularAcceleration = Real(final quantity = "AngularAcceleration", final unit = "rad/s2") "Angular acceleration, in rad/s2";
  type Force = Real(final quantity = "Force", final unit = "N") "Force, in N";
  type Torque = Real(final quantity = "Torque", final unit = "N.m") "Torque, in N.m";
  type TorqueRate = Real(final quantity = "TorqueRate", final unit = "N.m/s") "Rate of change of a torque, in N.m/s";
  type RotationalDampingConstant = Real(final quantity = "RotationalDampingConstant", final unit = "N.m.s/rad") "Torque per angular velocity, in N.m.s/rad";
  type RotationalSpringConstant = Real(final quantity = "RotationalSpringConstant", final unit = "N.m/rad") "Torque per angle, in N.m/rad";
  type Time = Real(final quantity = "Time", final unit = "s") "Time, in s";
  type Ratio = Real(final quantity = "Ratio", final unit = "1") "Dimensionless ratio";
  annotation (Documentation(info = "<html><p>Unit types after <code>Modelica.Units.SI</code>.</p></html>"));
end Types;
