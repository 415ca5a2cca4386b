within HexapodLeg;
model LinearSolve3 "Solution x of A x = b for a 3x3 matrix A, written out explicitly by Cramer's rule"
  Types.Inertia A[3, 3] "Matrix A: the joint-space mass matrix (revolute joints, so kg.m2)";
  Types.Torque b[3] "Right-hand side b: the net joint torques";
  Types.AngularAcceleration x[3] "Solution x = A^-1 b: the joint accelerations";
  Real det(final unit = "kg3.m6") "Determinant of A (of the mass matrix: kg3.m6)";
equation
  det = A[1, 1] * (A[2, 2] * A[3, 3] - A[2, 3] * A[3, 2]) - A[1, 2] * (A[2, 1] * A[3, 3] - A[2, 3] * A[3, 1]) + A[1, 3] * (A[2, 1] * A[3, 2] - A[2, 2] * A[3, 1]);
  x[1] = (b[1] * (A[2, 2] * A[3, 3] - A[2, 3] * A[3, 2]) - A[1, 2] * (b[2] * A[3, 3] - A[2, 3] * b[3]) + A[1, 3] * (b[2] * A[3, 2] - A[2, 2] * b[3])) / det;
  x[2] = (A[1, 1] * (b[2] * A[3, 3] - A[2, 3] * b[3]) - b[1] * (A[2, 1] * A[3, 3] - A[2, 3] * A[3, 1]) + A[1, 3] * (A[2, 1] * b[3] - b[2] * A[3, 1])) / det;
  x[3] = (A[1, 1] * (A[2, 2] * b[3] - b[2] * A[3, 2]) - A[1, 2] * (A[2, 1] * b[3] - b[2] * A[3, 1]) + b[1] * (A[2, 1] * A[3, 2] - A[2, 2] * A[3, 1])) / det;
  annotation (Documentation(info = "<html>
<p>Used for the forward dynamics of <code>LegDynamic</code>, <code>M qdd = b</code>,
so its variables carry the units of that use (mass matrix in kg.m2, torques
in N.m, accelerations in rad/s2). Each unknown is given by its own explicit
equation. Written as the implicit system <code>A * x = b</code>, rumoca 0.9.20's FMI 3 export would
compile it silently wrong (the states never move). A mass matrix is
symmetric positive definite, so <code>det</code> never vanishes.</p>
</html>"));
end LinearSolve3;
