within HexapodLeg;
model ServoJoint "Hobby-servo joint drive: PI speed loop, torque limited to the stall torque, friction, reflected rotor inertia"
  Types.Torque tau_stall "Stall torque: the largest torque the servo delivers at its output (bound by the enclosing model)";
  Types.RotationalDampingConstant K_p "Proportional gain of the speed loop (bound by the enclosing model)";
  Types.RotationalSpringConstant K_i "Integral gain of the speed loop (bound by the enclosing model)";
  Types.Time T_aw "Anti-windup tracking time constant of the integrator (bound by the enclosing model)";
  Types.RotationalDampingConstant b "Viscous friction at the joint output (bound by the enclosing model)";
  Types.Inertia J_rotor "Rotor inertia of the motor, at the motor shaft (bound by the enclosing model)";
  Types.Ratio N "Gear ratio, motor speed over joint speed (bound by the enclosing model)";
  Types.AngularVelocity w_cmd "Joint speed command";
  Types.AngularVelocity w "Sensed joint speed";
  Types.Torque tau_i(start = 0, fixed = true) "Integral part of the torque demand (state; set its start by name)";
  Types.Torque tau_demand "Torque the speed loop asks for, before the limit";
  Types.Torque tau "Actuator torque at the joint output, limited to +-tau_stall";
  Types.Torque tau_friction "Viscous friction torque b w, opposing the motion";
  Types.Inertia J_reflected "Rotor inertia seen at the joint, J_rotor N^2";
  Real saturated(unit = "1") "1 while the torque demand exceeds the stall torque, else 0";
equation
  tau_demand = K_p * (w_cmd - w) + tau_i;
  tau = min(max(tau_demand, -tau_stall), tau_stall);
  der(tau_i) = K_i * (w_cmd - w) + (tau - tau_demand) / T_aw;
  tau_friction = b * w;
  J_reflected = J_rotor * N * N;
  saturated = if noEvent(abs(tau_demand) > tau_stall) then 1 else 0;
  annotation (Documentation(info = "<html>
<p>A PI loop on the joint speed: <code>tau_demand = K_p (w_cmd - w) + tau_i</code>,
<code>der(tau_i) = K_i (w_cmd - w) + (tau - tau_demand) / T_aw</code>, the
torque clipped to <code>+-tau_stall</code>; the second term of the
integrator is back-calculation anti-windup, so a saturated servo does not
wind up. The integral of a speed error is a position error, so the loop
holds the leg against gravity without a steady drift.</p>
<p>The friction <code>b w</code> lumps gear friction and the motor's back-EMF
damping: with <code>b = tau_stall / w_no_load</code> a servo at its limit
cannot exceed its rated no-load speed. The rotor inertia reaches the joint
multiplied by the square of the gear ratio (the rotor's gyroscopic
coupling is neglected).</p>
<p>The servo parameters are variables bound by equations in the enclosing
model: rumoca 0.9.20 freezes modifier bindings when the FMU is generated.
The integrator starts at 0 (servo switched on unloaded): set
<code>hip_servo.tau_i</code> etc. by name to start it elsewhere.</p>
</html>"));
end ServoJoint;
