within HexapodLeg;
function GaitFootTarget "Desired position of one foot at a time, one coordinate, in its leg's base frame: the walk plan in closed form"
  input Types.Time t "Time at which the target is wanted";
  input Types.Ratio axis "Which coordinate of the leg's base frame: 1 x, 2 y, 3 z";
  input Types.Ratio offset "The leg's phase offset, in cycles, in [0, 1)";
  input Types.Position mount_x "Hip (base frame origin) in the body frame, x";
  input Types.Position mount_y "Hip (base frame origin) in the body frame, y";
  input Types.Position mount_z "Hip (base frame origin) in the body frame, z";
  input Types.Angle mount_yaw "Turn of the leg's base frame about the body z axis";
  input Types.Position neutral_x "Neutral foot position in the body frame, x";
  input Types.Position neutral_y "Neutral foot position in the body frame, y";
  input Types.Ratio duty "Duty factor, in (0, 1)";
  input Types.Time T "Gait cycle";
  input Types.Ratio cycles "Gait cycles of walking (walk time cycles T)";
  input Real speed(final quantity = "Velocity", final unit = "m/s") "Body speed at full ramp";
  input Types.Angle heading "Direction of travel in the body frame";
  input Types.AngularVelocity yaw_rate "Turning rate at full ramp";
  input Types.Length step_height "Peak height of a swing";
  input Types.Length body_height "Body frame above the ground";
  input Types.Position shift_x "Body shift, x, walking frame";
  input Types.Position shift_y "Body shift, y, walking frame";
  input Types.Position shift_z "Body shift, z, walking frame";
  input Types.Angle roll "Body roll offset";
  input Types.Angle pitch "Body pitch offset";
  input Types.Angle yaw "Body yaw offset";
  output Types.Position y "The coordinate of the desired foot position, leg base frame";
protected
  Types.Time T_walk "End of the commanded walk, cycles T";
  Types.Time swing "Duration of a swing, (1 - duty) T";
  Types.Ratio k_first "Index of the leg's first swing (0, or 1 if the start rule skips swing 0)";
  Types.Ratio k_last "Index of its last swing: the last lift-off before the walk time";
  Types.Time t_lift_first "Lift-off of the first swing (0 if that swing is under way at the start)";
  Types.Ratio m "Index of the last swing landed by t (k_first - 1 if none)";
  Types.Ratio ks "The swing after it, m + 1: under way at t or still to come";
  Types.Time tl "Lift-off of swing ks";
  Types.Time tt "Touch-down of swing ks";
  Types.Time s "Time at which a foothold is the neutral point carried by the walking frame";
  Types.Position gx "Walking frame at s, x, world";
  Types.Position gy "Walking frame at s, y, world";
  Types.Angle gpsi "Walking frame at s, yaw";
  Types.Position ax "Start point of the swing (or the standing foot), x, world";
  Types.Position ay "Start point of the swing (or the standing foot), y, world";
  Types.Position bx "End point of the swing (its foothold), x, world";
  Types.Position by "End point of the swing (its foothold), y, world";
  Types.Ratio u "Normalised swing time, in [0, 1]";
  Types.Ratio mj "Minimum-jerk profile of u, 10 u^3 - 15 u^4 + 6 u^5";
  Types.Position px "Desired foot, x, world";
  Types.Position py "Desired foot, y, world";
  Types.Position pz "Desired foot, z, world (0 on the ground)";
  Types.Angle byaw "Body yaw, walking frame yaw plus the offset";
  Types.Position dx "Foot relative to the body origin, x, world";
  Types.Position dy "Foot relative to the body origin, y, world";
  Types.Position dz "Foot relative to the body origin, z, world";
  Types.Position qx "Foot relative to the body origin minus the hip, x, body frame";
  Types.Position qy "Foot relative to the body origin minus the hip, y, body frame";
  Types.Position qz "Foot relative to the body origin minus the hip, z, body frame";
algorithm
  // The lift-off and touch-down times of swing k are (k + duty - offset) T and (k + 1 - offset) T,
  // written in the same order of operations as cosim.gait.plan_walk, so the switching decisions
  // (start rule, stop rule) come out the same in double precision.
  T_walk := cycles * T;
  swing := (1 - duty) * T;
  // Start rule: every foot starts down; a swing already under way at t = 0 is skipped unless
  // at least half of it is still ahead (then it starts at once).
  k_first := 0;
  t_lift_first := (0 + duty - offset) * T;
  if t_lift_first < 0 then
    if (0 + 1 - offset) * T < 0.5 * swing then
      k_first := 1;
      t_lift_first := (1 + duty - offset) * T;
    else
      t_lift_first := 0;
    end if;
  end if;
  // Stop rule: no lift-off at or after the walk time (1e-12 s: as the plan).
  k_last := floor((T_walk - 1e-12) / T + offset - duty);
  if (k_last + 1 + duty - offset) * T < T_walk - 1e-12 then
    k_last := k_last + 1;
  end if;
  if (k_last + duty - offset) * T >= T_walk - 1e-12 then
    k_last := k_last - 1;
  end if;
  // The last swing landed by t: the largest k with (k + 1 - offset) T <= t.
  m := floor(t / T + offset - 1);
  if (m + 2 - offset) * T <= t then
    m := m + 1;
  end if;
  if (m + 1 - offset) * T > t then
    m := m - 1;
  end if;
  if m > k_last then
    m := k_last;
  end if;
  ks := m + 1;
  tl := if ks < k_first + 0.5 then t_lift_first else (ks + duty - offset) * T;
  tt := (ks + 1 - offset) * T;
  // Where the foot stands (or the swing starts): the foothold of swing m, or neutral at t = 0.
  s := if m < k_first - 0.5 then 0 else min((m + 1 - offset) * T + 0.5 * duty * T, T_walk);
  gx := GaitWalkingFrame(s, 1, T_walk, T, speed, heading, yaw_rate);
  gy := GaitWalkingFrame(s, 2, T_walk, T, speed, heading, yaw_rate);
  gpsi := GaitWalkingFrame(s, 3, T_walk, T, speed, heading, yaw_rate);
  ax := gx + cos(gpsi) * neutral_x - sin(gpsi) * neutral_y;
  ay := gy + sin(gpsi) * neutral_x + cos(gpsi) * neutral_y;
  px := ax;
  py := ay;
  pz := 0;
  if ks > k_first - 0.5 and ks < k_last + 0.5 and t > tl and t < tt then
    // In swing: to the neutral point carried by the walking frame to the middle of the coming
    // stance (or to the walk's end); minimum jerk horizontally, 64 u^3 (1 - u)^3 vertically.
    s := min(tt + 0.5 * duty * T, T_walk);
    gx := GaitWalkingFrame(s, 1, T_walk, T, speed, heading, yaw_rate);
    gy := GaitWalkingFrame(s, 2, T_walk, T, speed, heading, yaw_rate);
    gpsi := GaitWalkingFrame(s, 3, T_walk, T, speed, heading, yaw_rate);
    bx := gx + cos(gpsi) * neutral_x - sin(gpsi) * neutral_y;
    by := gy + sin(gpsi) * neutral_x + cos(gpsi) * neutral_y;
    u := (t - tl) / (tt - tl);
    mj := u * u * u * (10 + u * (-15 + 6 * u));
    px := ax + mj * (bx - ax);
    py := ay + mj * (by - ay);
    pz := step_height * 64 * u * u * u * (1 - u) * (1 - u) * (1 - u);
  end if;
  // Into the leg's base frame: the body is the walking frame at t, shifted, raised and posed,
  // Trans(x, y, z) Rot_z(yaw) Rot_y(pitch) Rot_x(roll); the foot is R^T (p - r_body) - mount, turned by -mount_yaw.
  gx := GaitWalkingFrame(t, 1, T_walk, T, speed, heading, yaw_rate);
  gy := GaitWalkingFrame(t, 2, T_walk, T, speed, heading, yaw_rate);
  gpsi := GaitWalkingFrame(t, 3, T_walk, T, speed, heading, yaw_rate);
  byaw := gpsi + yaw;
  dx := px - (gx + cos(gpsi) * shift_x - sin(gpsi) * shift_y);
  dy := py - (gy + sin(gpsi) * shift_x + cos(gpsi) * shift_y);
  dz := pz - (body_height + shift_z);
  qx := cos(byaw) * cos(pitch) * dx + sin(byaw) * cos(pitch) * dy - sin(pitch) * dz - mount_x;
  qy := (-sin(byaw) * cos(roll) + cos(byaw) * sin(pitch) * sin(roll)) * dx + (cos(byaw) * cos(roll) + sin(byaw) * sin(pitch) * sin(roll)) * dy + cos(pitch) * sin(roll) * dz - mount_y;
  qz := (sin(byaw) * sin(roll) + cos(byaw) * sin(pitch) * cos(roll)) * dx + (-cos(byaw) * sin(roll) + sin(byaw) * sin(pitch) * cos(roll)) * dy + cos(pitch) * cos(roll) * dz - mount_z;
  if axis < 1.5 then
    y := cos(mount_yaw) * qx + sin(mount_yaw) * qy;
  elseif axis < 2.5 then
    y := -sin(mount_yaw) * qx + cos(mount_yaw) * qy;
  else
    y := qz;
  end if;
  annotation (Documentation(info = "<html>
<p>The foot target of <code>cosim.gait.plan_walk</code>, evaluated at any
time instead of tabulated: leg <code>i</code> swings from <code>(k + duty -
offset) T</code> to <code>(k + 1 - offset) T</code> for the swings
<code>k_first..k_last</code>; the start rule (a swing under way at
<code>t = 0</code> runs from 0 if at least half of it is ahead, else it is
skipped) and the stop rule (no lift-off at or after <code>cycles T</code>)
fix that range. A stance foot stands on its foothold, the neutral point
carried by the walking frame (<code>GaitWalkingFrame</code>) to
<code>min(touch-down + duty T / 2, cycles T)</code>; a swing foot moves to
its next foothold with a minimum-jerk profile horizontally and
<code>step_height 64 u^3 (1 - u)^3</code> vertically. The world point is then
expressed in the leg's base frame through the body pose at <code>t</code>.</p>
<p>The swing indices are found with <code>floor</code> and then corrected
with the same comparisons as the plan, so a time that falls exactly on a
lift-off or touch-down is classified as the plan classifies it.</p>
</html>"));
end GaitFootTarget;
