within HexapodLeg;
block StrokeTrajectory "The study's strictly forward stroke: the desired foot path moves a stroke length along a direction at constant speed, then holds"
  parameter Real speed(final quantity = "Velocity", final unit = "m/s", min = 0) = 0.02 "Foot speed along the stroke";
  parameter Types.Length stroke = 0.04 "Stroke length; the foot holds its end point after stroke / speed";
  parameter Types.Position x_start = 0 "Start point of the stroke (the foot's initial position), x, base frame";
  parameter Types.Position y_start = 0.037674316656756135 "Start point of the stroke (the foot's initial position), y, base frame";
  parameter Types.Position z_start = -0.14088320528055176 "Start point of the stroke (the foot's initial position), z, base frame";
  parameter Real dir_x(final unit = "1") = 1 "Stroke direction, x component, base frame (normalised inside: any non-zero vector)";
  parameter Real dir_y(final unit = "1") = 0 "Stroke direction, y component, base frame (normalised inside)";
  parameter Real dir_z(final unit = "1") = 0 "Stroke direction, z component, base frame (normalised inside)";

  output Types.Position foot_x_des "Desired foot position, x, resolved in the base frame";
  output Types.Position foot_y_des "Desired foot position, y, resolved in the base frame";
  output Types.Position foot_z_des "Desired foot position, z, resolved in the base frame";
  output Real foot_vx_des(final quantity = "Velocity", final unit = "m/s") "Desired foot velocity, x, resolved in the base frame";
  output Real foot_vy_des(final quantity = "Velocity", final unit = "m/s") "Desired foot velocity, y, resolved in the base frame";
  output Real foot_vz_des(final quantity = "Velocity", final unit = "m/s") "Desired foot velocity, z, resolved in the base frame";

protected
  Real dir_norm(final unit = "1") "Length of the direction vector (dir_x, dir_y, dir_z)";
  Types.Position travelled "Distance along the stroke at this time, min(speed time, stroke)";
  Real moving(final unit = "1") "1 during the stroke (speed time < stroke), 0 once it has ended";
equation
  dir_norm = sqrt(dir_x * dir_x + dir_y * dir_y + dir_z * dir_z);
  // The parameters appear in the equations themselves (no derived parameters):
  // rumoca 0.9.20 freezes parameter bindings, so a value set in the FMU must be read here.
  // noEvent: rumoca 0.9.20 cannot export the event-generating form of this relation
  // ("start for __pre__.c must serialize"); outputs are sampled at communication points anyway.
  moving = noEvent(if speed * time < stroke then 1 else 0);
  travelled = noEvent(if speed * time < stroke then speed * time else stroke);
  foot_x_des = x_start + travelled * dir_x / dir_norm;
  foot_y_des = y_start + travelled * dir_y / dir_norm;
  foot_z_des = z_start + travelled * dir_z / dir_norm;
  foot_vx_des = moving * speed * dir_x / dir_norm;
  foot_vy_des = moving * speed * dir_y / dir_norm;
  foot_vz_des = moving * speed * dir_z / dir_norm;
  annotation (
    experiment(StartTime = 0, StopTime = 2, Interval = 0.001),
    Documentation(info = "<html>
<p>The desired foot path of the study's stroke scenario
(<code>cosim.trajectory.stroke</code>): from the start point the foot moves
<code>stroke</code> along the unit vector of <code>(dir_x, dir_y, dir_z)</code>
at <code>speed</code>; at and after <code>time = stroke / speed</code> the
velocity is 0 and the position holds the end point. The defaults are the
study's: 40 mm along +x at 20 mm/s from the foot position at the initial
joint angles (90, 50, 90 deg) with L1, L2, L3 = 50, 100, 100 mm.</p>
<p>Outputs are pure functions of time, sampled at the communication points;
the velocity is the path's exact derivative, which equals the chord velocity
the Python master uses on a straight stroke.</p>
</html>"));
end StrokeTrajectory;
