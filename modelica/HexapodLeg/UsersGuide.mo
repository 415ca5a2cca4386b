within HexapodLeg;
package UsersGuide "User's guide: the rumoca 0.9.20 workarounds this package uses, and what a standard Modelica tool would write instead"
  annotation (Documentation(info = "<html>
<p>The package is compiled to FMI 3.0 FMUs by rumoca 0.9.20, whose FMI 3
export silently miscompiles or rejects several standard constructs (the
findings and the probe models behind them: the project's notes on rumoca
0.9.20). Every such construct is written here in a form that rumoca
compiles correctly and that is still plain Modelica (a standard tool should
accept it too; that is not tested here), only less idiomatic. The table lists each workaround, the classes that use it,
and the construct a model for a standard tool would use instead.</p>
<table border=\"1\" cellpadding=\"3\">
<tr><th>rumoca 0.9.20 problem</th><th>workaround used here</th><th>where</th><th>standard Modelica instead</th></tr>
<tr><td><code>connect()</code> of connectors whose members are arrays or
records: the downstream copies stay 0 (silent)</td>
<td>frames joined by written-out equalities,
<code>hip.frame_a.r_0 = base.frame_b.r_0; hip.frame_a.R = base.frame_b.R;</code>;
the connector <code>Frame</code> is never connected</td>
<td><code>Leg</code>, <code>LegDynamic</code> (and the frames of
<code>Frame</code>, <code>Base</code>, <code>Revolute</code>,
<code>DHLink</code>, <code>Body</code>)</td>
<td><code>connect(base.frame_b, hip.frame_a);</code></td></tr>
<tr><td>an implicit linear system such as <code>M * qdd = rhs</code>: the
states never move (silent)</td>
<td>the solve written out: Cramer's rule, one explicit equation per unknown
(<code>LinearSolve3</code>); the controller's inverse Jacobian in closed
form</td>
<td><code>LinearSolve3</code>, <code>LegDynamic</code> (<code>fd</code>),
<code>Controller</code>, <code>RobotDynamic</code> (the 24-DOF robot: each leg's
3x3 mass matrix inverted by its adjugate, the legs eliminated onto the body by
a Schur complement, the body's 6x6 system solved by 3x3 blocks)</td>
<td><code>M * der(w) = tau - b * w - h + transpose(J_v) * f;</code> (the tool
solves it), or <code>qdd = Modelica.Math.Matrices.solve(M, rhs)</code></td></tr>
<tr><td>start values bound to parameters are frozen when the FMU is
generated; <code>initial equation</code> sections are ignored (the states
start at 0)</td>
<td>literal start values on the states, set by the states' own names
(<code>hip.phi</code>, <code>hip.w</code>, <code>hip_servo.tau_i</code>)
before initialisation</td>
<td><code>Revolute</code>, <code>ServoJoint</code>, <code>Leg</code>,
<code>LegDynamic</code>, <code>RobotDynamic</code> (the body's pose and twist
<code>x_b..wz_b</code> as scalar states)</td>
<td><code>parameter SI.Angle q0_1 = pi/2;</code> with
<code>Revolute hip(phi(start = q0_1, fixed = true))</code>, or
<code>initial equation hip.phi = q0_1;</code></td></tr>
<tr><td>a binding in a component modifier (<code>DHLink link1(a = L1)</code>)
is evaluated once, when the FMU is generated: setting <code>L1</code> later
does not reach the component (silent)</td>
<td>component \"parameters\" declared as variables and bound by equations in
the enclosing model (<code>link1.a = L1; body1.m = m_1; hip_servo.b = b_1;</code>)</td>
<td><code>DHLink</code>, <code>Body</code>, <code>ServoJoint</code> (bound in
<code>Leg</code> and <code>LegDynamic</code>)</td>
<td><code>parameter SI.Length a;</code> in the component and
<code>DHLink link1(a = L1);</code>, <code>Body body1(m = m_1, ...)</code></td></tr>
<tr><td>the same freezing for derived parameters
(<code>parameter Real x = f(p)</code>)</td>
<td>derived quantities computed in equations as variables: the link bodies'
<code>m_i</code>, <code>rc_i_*</code>, <code>I_i_*</code> from the tube and
end-body constituents (read after initialisation, not from the
modelDescription); the stroke direction's norm; the controller uses
<code>L1..L3</code> in its equations directly</td>
<td><code>LegDynamic</code>, <code>StrokeTrajectory</code>,
<code>Controller</code>, <code>Gait</code> (the whole walk plan: explicit
equations on the parameters; written instead as functions with reassigned
local variables, which rumoca inlines, the generated C grew to gigabytes),
<code>ClosedController</code></td>
<td><code>final parameter SI.Mass m_1 = rho_1 * L1 + m_end_1;</code> (a
calculated parameter, listed with its value in the modelDescription)</td></tr>
<tr><td>an <code>if</code> on a relation that would generate an event fails
code generation (\"start for __pre__.c must serialize\")</td>
<td>the condition wrapped in <code>noEvent(...)</code>; the outputs are
sampled at communication points, and the switching is continuous in the
state (a flag, a clipped path)</td>
<td><code>ServoJoint</code> (<code>saturated</code>),
<code>StrokeTrajectory</code> (<code>moving</code>,
<code>travelled</code>), <code>Gait</code> (swing indices, start and stop
rules), <code>ClosedController</code> (damping, speed limit; there even
<code>abs</code>, <code>min</code> and <code>max</code> outside
<code>noEvent</code> make rumoca drop the Co-Simulation interface from the
FMU without a message)</td>
<td><code>saturated = if abs(tau_demand) &gt; tau_stall then 1 else 0;</code>
with state events at the switching</td></tr>
<tr><td>a top-level <code>output</code> that is also a state is exported as
<code>causality=\"local\"</code>: it is no longer an output</td>
<td>the state and the output have separate names:
<code>output SI.Angle q_1 = hip.phi;</code></td>
<td><code>Leg</code>, <code>LegDynamic</code></td>
<td><code>output SI.Angle q_1;</code> with <code>der(q_1) = ...</code>
(or an output connector connected to the joint's angle)</td></tr>
<tr><td><code>identity(3)</code> is emitted as an undefined <code>eye(3)</code>
(C compile error)</td>
<td>the identity matrix written out, <code>{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}</code></td>
<td><code>Base</code></td>
<td><code>frame_b.R = identity(3);</code></td></tr>
<tr><td>functions whose output is a matrix, and calls of functions with
several outputs <code>(a, b) = f(x)</code>, fail to compile</td>
<td>rotation matrices and inertia transformations written inline in the
equations</td>
<td><code>Revolute</code> (<code>Rot_z</code>), <code>DHLink</code>
(<code>Rot_x</code>), <code>Body</code> (<code>R I_a R^T</code>)</td>
<td><code>function rotZ input SI.Angle phi; output Real R[3, 3]; algorithm
R := {{cos(phi), -sin(phi), 0}, {sin(phi), cos(phi), 0}, {0, 0, 1}}; end rotZ;</code>,
or <code>Modelica.Mechanics.MultiBody.Frames</code></td></tr>
<tr><td>(importer, not rumoca) Ecos reads FMI 3 array variables as 0</td>
<td>every interface variable a scalar: <code>q_1..q_3</code>,
<code>foot_x/y/z</code>, <code>f_foot_x/y/z</code>, ...</td>
<td><code>Leg</code>, <code>LegDynamic</code>, <code>Controller</code>,
<code>StrokeTrajectory</code>, <code>Gait</code>,
<code>ClosedController</code></td>
<td><code>input SI.Force f_foot[3];</code>, <code>output SI.Angle q[3];</code></td></tr>
<tr><td>the FMI 2.0 target (<code>codegen(\"fmi2\")</code>) fails on any use of
<code>time</code>: the smallest failing model is <code>output Real y; equation y = time;</code>
(\"missing emitted symbol for source reference `time`\"; in an expression,
<code>y = k * time</code>: \"Binary expression missing 'rhs' field\")</td>
<td>a clock state, <code>Types.Time clock(start = 0, fixed = true); der(clock) = 1;</code>,
read where <code>time</code> would be, in both FMI versions (it differs from
<code>time</code> by rounding, about 1e-15 s)</td>
<td><code>StrokeTrajectory</code>, <code>Gait</code></td>
<td><code>time</code></td></tr>
</table>
<p>Not a workaround but a choice: the package declares its own unit types
(<code>Types</code>, after <code>Modelica.Units.SI</code>) so that it needs no
Modelica Standard Library; with the library loaded a standard model would use
<code>Modelica.Units.SI</code> and, for the leg itself,
<code>Modelica.Mechanics.MultiBody</code>.</p>
<p>Each workaround is verified where it matters: the FMUs' outputs are
compared with independent computations (Python kinematics, Pinocchio), and
every parameter and start value a user may set is shown to change the run
(the project's tests <code>test_fmu.py</code>, <code>test_dynamics.py</code>,
<code>test_exchange.py</code>).</p>
</html>"));
end UsersGuide;
