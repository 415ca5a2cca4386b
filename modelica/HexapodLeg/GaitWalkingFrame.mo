within HexapodLeg;
function GaitWalkingFrame "Planar pose of the walking frame at a time: x, y or yaw, in closed form (ramped body velocity and turning)"
  input Types.Time t "Time at which the frame is wanted";
  input Types.Ratio axis "Which coordinate: 1 x, 2 y (m, world), 3 the yaw psi (rad)";
  input Types.Time T_walk "End of the commanded walk, cycles cycle_time (>= cycle_time, so the ramps do not overlap)";
  input Types.Time T "Gait cycle; the ramps last half a cycle each";
  input Real speed(final quantity = "Velocity", final unit = "m/s") "Body speed at full ramp";
  input Types.Angle heading "Direction of travel in the body frame";
  input Types.AngularVelocity yaw_rate "Turning rate at full ramp";
  output Real y(final unit = "1") "The coordinate: x or y in m, psi in rad (unit 1 because it depends on axis)";
protected
  Types.Time S "Integral of the speed scale s from 0 to t";
  Types.Time u "Time left until the walk ends (stop ramp)";
  Types.Angle psi "Yaw of the walking frame, yaw_rate S";
algorithm
  // The speed scale s rises as sin^2(pi t / T) over the first half cycle and falls as
  // sin^2(pi (T_walk - t) / T) over the last; int sin^2(pi u / T) du = u/2 - T sin(2 pi u / T) / (4 pi).
  // 6.283185307179586 and 12.566370614359172 are 2 pi and 4 pi in double precision.
  if t < 0.5 * T then
    S := 0.5 * t - T / 12.566370614359172 * sin(6.283185307179586 * t / T);
  elseif t <= T_walk - 0.5 * T then
    S := 0.25 * T + (t - 0.5 * T);
  elseif t < T_walk then
    u := max(T_walk - t, 0);
    S := T_walk - 0.5 * T - (0.5 * u - T / 12.566370614359172 * sin(6.283185307179586 * u / T));
  else
    S := T_walk - 0.5 * T;
  end if;
  psi := yaw_rate * S;
  if axis > 2.5 then
    y := psi;
  elseif abs(yaw_rate) > 0 then
    // On a circle: the heading turns with the frame.
    y := if axis < 1.5 then speed * (sin(psi + heading) - sin(heading)) / yaw_rate else speed * (cos(heading) - cos(psi + heading)) / yaw_rate;
  else
    y := if axis < 1.5 then speed * S * cos(heading) else speed * S * sin(heading);
  end if;
  annotation (Documentation(info = "<html>
<p>The walking frame <code>G(t)</code> of <code>cosim.gait.walking_frame</code>:
it moves on the ground with the commanded body velocity (<code>speed</code>
along <code>heading</code>, body frame) and turning rate, both scaled by a
ramp <code>s(t)</code> that rises as <code>sin^2</code> over the first half
cycle and falls over the last (zero acceleration at start and stop). With
<code>S = int s dt</code> in closed form, <code>psi = yaw_rate S</code> and the
position is <code>speed (sin(psi + heading) - sin(heading), cos(heading) -
cos(psi + heading)) / yaw_rate</code>, or <code>speed S (cos heading, sin
heading)</code> without turning.</p>
<p>One coordinate per call (<code>axis</code>), because functions with
several outputs do not compile with rumoca 0.9.20.</p>
</html>"));
end GaitWalkingFrame;
