within HexapodLeg;
package Types "SI unit types used by the leg (no Modelica Standard Library needed)"
  type Angle = Real(final quantity = "Angle", final unit = "rad", displayUnit = "deg") "Angle, in rad";
  type AngularVelocity = Real(final quantity = "AngularVelocity", final unit = "rad/s") "Angular velocity, in rad/s";
  type Length = Real(final quantity = "Length", final unit = "m", min = 0) "Length, in m";
  type Position = Real(final quantity = "Length", final unit = "m") "Position coordinate, in m";
  annotation (Documentation(info = "<html><p>Unit types after <code>Modelica.Units.SI</code>.</p></html>"));
end Types;
