/* The 3D viewer of a run (cosim/figures/viewer.py writes the page around it; three.js draws).
 *
 * cosimViewer(id) reads the JSON in #<id>-data, builds the scene in #<id> and shows one frame: the robot
 * (links, joints, feet, body through the hips), the support polygon, the centre of mass's ground
 * projection, the feet's forces as arrows; beside it plots over time with a cursor; below them play/pause,
 * step buttons and a time slider. Positions in the data are m; the scene is in mm.
 * The URL fragment #t=SECONDS chooses the frame (#t=1.5&size=1100x600 also fixes the viewer's size). After every drawn frame the state (time, frame, feet as
 * drawn in m, errors, first-frame time) goes as JSON into #<id>-state, for tests and benchmarks.
 */
function cosimViewer(id) {
  "use strict";
  const root = document.getElementById(id);
  const data = JSON.parse(document.getElementById(id + "-data").textContent);
  const stateEl = document.createElement("pre");
  stateEl.id = id + "-state";
  stateEl.hidden = true;
  document.body.appendChild(stateEl);
  const state = {ready: false, errors: [], webgl: true};
  const writeState = () => { stateEl.textContent = JSON.stringify(state); };
  window.addEventListener("error", (e) => { state.errors.push(String(e.message)); writeState(); });
  const consoleError = console.error;
  console.error = function (...args) { state.errors.push(args.map(String).join(" ")); writeState(); consoleError.apply(console, args); };

  const MM = 1000;
  const decode = (a) => {
    if (!a) return null;
    const s = atob(a.b64);
    const bytes = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) bytes[i] = s.charCodeAt(i);
    const T = {f64: Float64Array, f32: Float32Array, u8: Uint8Array}[a.dtype];
    return new T(bytes.buffer);
  };
  const t = decode(data.t);
  const nF = t.length;
  const nL = data.legs.length;
  const P = decode(data.points);          // (frames, legs, 4, 3), m
  const stance = decode(data.stance);     // (frames, legs)
  const com = decode(data.com);           // (frames, 3), m
  const poly = decode(data.polygon);      // (frames, legs, 2), m, NaN-padded
  const forces = decode(data.forces);     // (frames, legs, 3), N
  const footDes = decode(data.foot_des);  // (frames, 3), m
  const pt = (k, i, p, a) => P[((k * nL + i) * 4 + p) * 3 + a];

  // --- layout ------------------------------------------------------------------------------------
  if (!document.getElementById("cosim-viewer-style")) {
    const style = document.createElement("style");
    style.id = "cosim-viewer-style";
    style.textContent = `
.cosim-viewer { display: flex; flex-direction: column; min-height: 420px; box-sizing: border-box;
  font: 12px system-ui, sans-serif; color: #222; background: #fff; }
.cosim-viewer .cv-main { flex: 1; display: flex; min-height: 0; }
.cosim-viewer .cv-view { flex: 3; position: relative; min-width: 0; background: #f4f6f8; }
.cosim-viewer .cv-view canvas { display: block; width: 100%; height: 100%; }
.cosim-viewer .cv-legend { position: absolute; left: 6px; top: 4px; pointer-events: none; line-height: 1.35; }
.cosim-viewer .cv-side { flex: 2; display: flex; flex-direction: column; min-width: 0; }
.cosim-viewer .cv-side canvas { flex: 1; min-height: 0; width: 100%; display: block; cursor: crosshair; }
.cosim-viewer .cv-bar { display: flex; align-items: center; gap: 6px; padding: 4px 6px; border-top: 1px solid #ccc; }
.cosim-viewer .cv-bar input[type=range] { flex: 1; }
.cosim-viewer .cv-bar button { min-width: 2.4em; }
.cosim-viewer .cv-time { font-variant-numeric: tabular-nums; min-width: 12em; }
.cosim-viewer .cv-caption { padding: 2px 6px 4px; color: #555; }
.cosim-viewer .cv-message { position: absolute; inset: 0; display: flex; align-items: center; justify-content: center; }`;
    document.head.appendChild(style);
  }
  root.innerHTML = `
<div class="cv-main"><div class="cv-view"><div class="cv-legend"></div></div><div class="cv-side"></div></div>
<div class="cv-bar">
  <button class="cv-back" title="one frame back (left arrow)">&#9664;&#9646;</button>
  <button class="cv-play" title="play / pause (space)">&#9654;</button>
  <button class="cv-fwd" title="one frame on (right arrow)">&#9646;&#9654;</button>
  <input class="cv-slider" type="range" min="0" max="${nF - 1}" step="1" value="0" aria-label="time">
  <span class="cv-time"></span>
  <select class="cv-speed" title="playback speed"><option value="0.25">0.25x</option><option value="0.5">0.5x</option>
  <option value="1" selected>1x</option><option value="2">2x</option><option value="4">4x</option></select>
</div>
<div class="cv-caption"></div>`;
  // #size=WxH fixes the viewer's size in CSS px (screenshots that match a DOM dump taken in another window).
  const sized = /(?:^|[#&])size=(\d+)x(\d+)/.exec(window.location.hash);
  if (sized) { root.style.width = sized[1] + "px"; root.style.height = sized[2] + "px"; }
  const $ = (c) => root.querySelector(c);
  const view = $(".cv-view");
  $(".cv-caption").textContent = data.caption;
  $(".cv-legend").innerHTML = data.legs.map((name, i) =>
    `<span style="color:${data.colours[i]}">&#9632;</span> ${name}`).join("<br>") +
    (data.kind === "walk" ? "<br><span style='color:#888'>&#9632;</span> support polygon" +
      "<br>&#10005; centre of mass on the ground" + (forces ? "<br>&#8593; foot force" : "") : "");

  // --- the scene (mm, z up) --------------------------------------------------------------------------
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f6f8);
  scene.add(new THREE.AmbientLight(0xffffff, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 2.0);
  sun.position.set(-0.4, -0.6, 1.0);
  scene.add(sun);
  const lo = [Infinity, Infinity, 0], hi = [-Infinity, -Infinity, 0];
  for (let j = 0; j < P.length; j++) {
    const a = j % 3, v = MM * P[j];
    if (v < lo[a]) lo[a] = v;
    if (v > hi[a]) hi[a] = v;
  }
  const centre = new THREE.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2);
  const extent = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 50);
  const camera = new THREE.PerspectiveCamera(35, 1.5, extent / 100, extent * 50);
  camera.up.set(0, 0, 1);
  // matplotlib's default 3D view of the PNG figures: azimuth -60 deg, elevation 25 deg.
  // Far enough that the run's bounding sphere fits the view's height.
  const reach = 0.5 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
  const az = -60 * Math.PI / 180, el = 25 * Math.PI / 180, dist = 1.08 * Math.max(reach, 25) / Math.sin(17.5 * Math.PI / 180);
  camera.position.set(centre.x + dist * Math.cos(el) * Math.cos(az), centre.y + dist * Math.cos(el) * Math.sin(az),
                      centre.z + dist * Math.sin(el));
  const grid = 50;  // mm between grid lines
  const gridSize = grid * Math.ceil((Math.max(hi[0] - lo[0], hi[1] - lo[1]) + 4 * grid) / grid / 2) * 2;
  const ground = new THREE.GridHelper(gridSize, gridSize / grid, 0x9aa4ae, 0xd0d6dc);
  ground.rotation.x = Math.PI / 2;
  // The ground: z = 0 of the world for a walk; for one leg the plane of its lowest foot point (its base frame's z = 0
  // is the hip's height).
  ground.position.set(grid * Math.round(centre.x / grid), grid * Math.round(centre.y / grid), MM * (data.ground_z || 0));
  scene.add(ground);
  scene.add(new THREE.AxesHelper(40));

  let renderer = null;
  try {
    renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
  } catch (e) {
    state.webgl = false;
    const msg = document.createElement("div");
    msg.className = "cv-message";
    msg.textContent = "This browser gives no WebGL: the 3D view cannot be drawn (the plots still show the run).";
    view.appendChild(msg);
  }
  let controls = null;
  if (renderer) {
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    view.insertBefore(renderer.domElement, view.firstChild);
    controls = new OrbitControls(camera, renderer.domElement);
    controls.target.copy(centre);
    controls.update();
    controls.addEventListener("change", () => render());
  }

  const lambert = (c, extra) => new THREE.MeshLambertMaterial(Object.assign({color: c}, extra || {}));
  const Y = new THREE.Vector3(0, 1, 0);
  const radius = Math.max(2, extent / 150);
  const rodGeom = new THREE.CylinderGeometry(1, 1, 1, 14);
  const ballGeom = new THREE.SphereGeometry(1, 16, 12);
  const legs = [];
  for (let i = 0; i < nL; i++) {
    const m = lambert(data.colours[i]);
    const rods = [0, 1, 2].map(() => { const r = new THREE.Mesh(rodGeom, m); scene.add(r); return r; });
    const balls = [0, 1, 2, 3].map((p) => {
      const b = new THREE.Mesh(ballGeom, p === 3 ? m : lambert(0x444444));
      b.scale.setScalar(p === 3 ? 1.6 * radius : 1.25 * radius);
      scene.add(b);
      return b;
    });
    let arrow = null;
    if (forces) {
      arrow = new THREE.ArrowHelper(new THREE.Vector3(0, 0, 1), new THREE.Vector3(), 1, 0xcc2222, 8, 5);
      scene.add(arrow);
    }
    // The foot's path over the whole run, faint.
    const path = new Float32Array(3 * nF);
    for (let k = 0; k < nF; k++) for (let a = 0; a < 3; a++) path[3 * k + a] = MM * pt(k, i, 3, a);
    const pg = new THREE.BufferGeometry();
    pg.setAttribute("position", new THREE.BufferAttribute(path, 3));
    scene.add(new THREE.Line(pg, new THREE.LineBasicMaterial({color: data.colours[i], transparent: true, opacity: 0.45})));
    legs.push({rods, balls, arrow});
  }
  if (footDes) {
    const path = new Float32Array(3 * nF);
    for (let j = 0; j < 3 * nF; j++) path[j] = MM * footDes[j];
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.BufferAttribute(path, 3));
    const line = new THREE.Line(g, new THREE.LineDashedMaterial({color: 0x1f77b4, dashSize: 3, gapSize: 2}));
    line.computeLineDistances();
    scene.add(line);
  }
  const fan = (n) => {
    // A flat polygon of up to n vertices (a triangle fan), redrawn each frame; and its outline.
    const fill = new THREE.BufferGeometry();
    fill.setAttribute("position", new THREE.BufferAttribute(new Float32Array(9 * Math.max(n - 2, 1)), 3));
    const edge = new THREE.BufferGeometry();
    edge.setAttribute("position", new THREE.BufferAttribute(new Float32Array(3 * n), 3));
    return {fill, edge, set(vs) {
      const e = edge.attributes.position.array, f = fill.attributes.position.array;
      vs.forEach((v, j) => e.set(v, 3 * j));
      for (let j = 1; j + 1 < vs.length; j++) { f.set(vs[0], 9 * (j - 1)); f.set(vs[j], 9 * (j - 1) + 3); f.set(vs[j + 1], 9 * (j - 1) + 6); }
      edge.setDrawRange(0, vs.length);
      fill.setDrawRange(0, vs.length >= 3 ? 3 * (vs.length - 2) : 0);
      edge.attributes.position.needsUpdate = true;
      fill.attributes.position.needsUpdate = true;
      edge.computeBoundingSphere();
      fill.computeBoundingSphere();
    }};
  };
  let body = null, support = null, comMark = null, comBall = null, comDrop = null;
  if (data.body_order.length >= 3) {
    body = fan(data.body_order.length);
    scene.add(new THREE.Mesh(body.fill, lambert(0x9aa0a6, {transparent: true, opacity: 0.55, side: THREE.DoubleSide})));
    scene.add(new THREE.LineLoop(body.edge, new THREE.LineBasicMaterial({color: 0x333333})));
  }
  if (poly) {
    support = fan(nL);
    scene.add(new THREE.Mesh(support.fill, new THREE.MeshBasicMaterial({color: 0x777777, transparent: true, opacity: 0.18,
                                                                         side: THREE.DoubleSide, depthWrite: false})));
    scene.add(new THREE.LineLoop(support.edge, new THREE.LineBasicMaterial({color: 0x666666})));
  }
  if (com) {
    const s = 1.5 * radius * 2;
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.BufferAttribute(new Float32Array([-s, -s, 0, s, s, 0, -s, s, 0, s, -s, 0]), 3));
    comMark = new THREE.LineSegments(g, new THREE.LineBasicMaterial({color: 0x000000}));
    scene.add(comMark);
    comBall = new THREE.Mesh(ballGeom, lambert(0x111111));
    comBall.scale.setScalar(1.2 * radius);
    scene.add(comBall);
    const d = new THREE.BufferGeometry();
    d.setAttribute("position", new THREE.BufferAttribute(new Float32Array(6), 3));
    comDrop = new THREE.Line(d, new THREE.LineDashedMaterial({color: 0x000000, dashSize: 4, gapSize: 3}));
    scene.add(comDrop);
  }
  let fmax = 0;
  if (forces) for (let j = 0; j < forces.length; j += 3) fmax = Math.max(fmax, Math.hypot(forces[j], forces[j + 1], forces[j + 2]));
  const fscale = fmax > 0 ? 0.35 * extent / fmax : 0;  // mm per N: the largest force a third of the scene

  // --- plots ----------------------------------------------------------------------------------------
  const side = $(".cv-side");
  const plots = data.plots.map((spec) => {
    const c = document.createElement("canvas");
    side.appendChild(c);
    const series = (spec.series || []).map((s) => Object.assign({}, s, {v: decode(s.values)}));
    return {spec, c, series, bg: null};
  });
  const tEnd = t[nF - 1] > t[0] ? t[nF - 1] : t[0] + 1;
  const PAD = {l: 44, r: 8, t: 16, b: 16};
  const xOf = (c, tt) => PAD.l + (c.width - PAD.l - PAD.r) * (tt - t[0]) / (tEnd - t[0]);
  function drawPlotBackground(p) {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(50, Math.round(p.c.clientWidth * dpr)), h = Math.max(40, Math.round(p.c.clientHeight * dpr));
    p.c.width = w; p.c.height = h;
    const bg = document.createElement("canvas");
    bg.width = w; bg.height = h;
    const g = bg.getContext("2d");
    g.scale(dpr, dpr);
    const W = w / dpr, H = h / dpr;
    const x = (tt) => PAD.l + (W - PAD.l - PAD.r) * (tt - t[0]) / (tEnd - t[0]);
    g.fillStyle = "#fff"; g.fillRect(0, 0, W, H);
    g.strokeStyle = "#bbb"; g.strokeRect(PAD.l, PAD.t, W - PAD.l - PAD.r, H - PAD.t - PAD.b);
    g.fillStyle = "#222"; g.font = "11px system-ui, sans-serif";
    g.fillText(p.spec.title, PAD.l, 11);
    g.fillStyle = "#555"; g.font = "10px system-ui, sans-serif";
    g.fillText(`${t[0].toFixed(2)} s`, PAD.l, H - 4);
    g.textAlign = "right"; g.fillText(`${tEnd.toFixed(2)} s`, W - PAD.r, H - 4);
    const top = PAD.t, bottom = H - PAD.b;
    if (p.spec.kind === "bars") {
      const rowH = (bottom - top) / nL;
      for (let i = 0; i < nL; i++) {
        g.fillStyle = data.colours[i];
        let a = -1;
        for (let k = 0; k <= nF; k++) {
          const on = k < nF && stance[k * nL + i];
          if (on && a < 0) a = k;
          if (!on && a >= 0) {
            const tb = k < nF ? t[k] : tEnd;
            g.fillRect(x(t[a]), top + i * rowH + 0.15 * rowH, Math.max(1, x(tb) - x(t[a])), 0.7 * rowH);
            a = -1;
          }
        }
        g.fillStyle = "#333"; g.textAlign = "right";
        g.fillText(`leg${i + 1}`, PAD.l - 3, top + (i + 0.65) * rowH);
      }
    } else {
      let ymin = Infinity, ymax = -Infinity;
      for (const s of p.series) for (const v of s.v) if (Number.isFinite(v)) { ymin = Math.min(ymin, v); ymax = Math.max(ymax, v); }
      if (!(ymax > ymin)) { ymin = (Number.isFinite(ymin) ? ymin : 0) - 1; ymax = ymin + 2; }
      const m = 0.06 * (ymax - ymin); ymin -= m; ymax += m;
      p.y = (v) => bottom - (bottom - top) * (v - ymin) / (ymax - ymin);
      g.textAlign = "right"; g.fillStyle = "#555";
      g.fillText(ymax.toPrecision(3), PAD.l - 3, top + 8);
      g.fillText(ymin.toPrecision(3), PAD.l - 3, bottom);
      if (ymin < 0 && ymax > 0) { g.strokeStyle = "#ddd"; g.beginPath(); g.moveTo(PAD.l, p.y(0)); g.lineTo(W - PAD.r, p.y(0)); g.stroke(); }
      g.save(); g.beginPath(); g.rect(PAD.l, top, W - PAD.l - PAD.r, bottom - top); g.clip();
      for (const s of p.series) {
        g.strokeStyle = s.colour; g.lineWidth = 1.2; g.setLineDash(s.dash ? [4, 3] : []);
        g.beginPath();
        let pen = false;
        for (let k = 0; k < nF; k++) {
          const v = s.v[k];
          if (!Number.isFinite(v)) { pen = false; continue; }
          if (pen) g.lineTo(x(t[k]), p.y(v)); else g.moveTo(x(t[k]), p.y(v));
          pen = true;
        }
        g.stroke();
      }
      g.restore();
    }
    p.bg = bg;
    p.dpr = dpr;
  }
  function drawPlot(p, k) {
    if (!p.bg) drawPlotBackground(p);
    const g = p.c.getContext("2d");
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.drawImage(p.bg, 0, 0);
    g.scale(p.dpr, p.dpr);
    const W = p.c.width / p.dpr, H = p.c.height / p.dpr;
    const xc = PAD.l + (W - PAD.l - PAD.r) * (t[k] - t[0]) / (tEnd - t[0]);
    g.strokeStyle = "#e00"; g.lineWidth = 1; g.setLineDash([]);
    g.beginPath(); g.moveTo(xc, PAD.t); g.lineTo(xc, H - PAD.b); g.stroke();
    const named = p.series.filter((s) => s.name !== "stall");
    if (named.length && named.length <= 3) {  // more values than that would run over the title
      g.font = "10px system-ui, sans-serif"; g.textAlign = "right";
      let xr = W - PAD.r;
      for (const s of named.slice().reverse()) {
        const txt = `${s.name} ${Number.isFinite(s.v[k]) ? s.v[k].toFixed(2) : "-"}`;
        g.fillStyle = s.colour; g.fillText(txt, xr, 11);
        xr -= g.measureText(txt).width + 8;
      }
    }
  }
  plots.forEach((p) => p.c.addEventListener("click", (e) => {
    const r = p.c.getBoundingClientRect();
    const frac = (e.clientX - r.left - PAD.l) / (r.width - PAD.l - PAD.r);
    show(nearest(t[0] + frac * (tEnd - t[0])));
  }));

  // --- one frame -------------------------------------------------------------------------------------
  let frame = 0;
  const v3 = (k, i, p) => new THREE.Vector3(MM * pt(k, i, p, 0), MM * pt(k, i, p, 1), MM * pt(k, i, p, 2));
  function place(k) {
    for (let i = 0; i < nL; i++) {
      const L = legs[i];
      const J = [0, 1, 2, 3].map((p) => v3(k, i, p));
      J.forEach((v, p) => L.balls[p].position.copy(v));
      for (let s = 0; s < 3; s++) {
        const d = new THREE.Vector3().subVectors(J[s + 1], J[s]);
        const len = d.length();
        L.rods[s].visible = len > 1e-9;
        if (len > 1e-9) {
          L.rods[s].position.addVectors(J[s], J[s + 1]).multiplyScalar(0.5);
          L.rods[s].quaternion.setFromUnitVectors(Y, d.divideScalar(len));
          L.rods[s].scale.set(radius, len, radius);
        }
      }
      const down = stance ? stance[k * nL + i] : 0;
      L.balls[3].scale.setScalar((down ? 2.0 : 1.3) * radius);
      if (L.arrow) {
        const f = new THREE.Vector3(forces[3 * (k * nL + i)], forces[3 * (k * nL + i) + 1], forces[3 * (k * nL + i) + 2]);
        const n = f.length();
        L.arrow.visible = n * fscale > 1;
        if (L.arrow.visible) {
          L.arrow.position.copy(J[3]);
          L.arrow.setDirection(f.divideScalar(n));
          L.arrow.setLength(n * fscale, Math.min(10, 0.3 * n * fscale), Math.min(6, 0.2 * n * fscale));
          L.tip = J[3].clone().addScaledVector(f, n * fscale);
        }
      }
    }
    if (body) body.set(data.body_order.map((i) => [MM * pt(k, i, 0, 0), MM * pt(k, i, 0, 1), MM * pt(k, i, 0, 2)]));
    if (support) {
      const vs = [];
      for (let i = 0; i < nL; i++) {
        const x = poly[2 * (k * nL + i)], y = poly[2 * (k * nL + i) + 1];
        if (Number.isFinite(x)) vs.push([MM * x, MM * y, 0.2]);
      }
      support.set(vs);
    }
    if (com) {
      const c = [MM * com[3 * k], MM * com[3 * k + 1], MM * com[3 * k + 2]];
      comMark.position.set(c[0], c[1], 0.3);
      comBall.position.set(c[0], c[1], c[2]);
      comDrop.geometry.attributes.position.array.set([c[0], c[1], c[2], c[0], c[1], 0]);
      comDrop.geometry.attributes.position.needsUpdate = true;
      comDrop.geometry.computeBoundingSphere();
      comDrop.computeLineDistances();
    }
  }
  function render() {
    if (!renderer) return;
    const w = view.clientWidth, h = view.clientHeight;
    const size = renderer.getSize(new THREE.Vector2());
    if (size.x !== w || size.y !== h) {
      renderer.setSize(w, h, false);
      camera.aspect = w / Math.max(h, 1);
      camera.updateProjectionMatrix();
    }
    renderer.render(scene, camera);
  }
  function screen(k) {
    // Where each leg's points fall on the page (CSS px): what a screenshot test compares.
    const r = renderer ? renderer.domElement.getBoundingClientRect() : view.getBoundingClientRect();
    const out = [];
    for (let i = 0; i < nL; i++) {
      out.push([0, 1, 2, 3].map((p) => {
        const v = v3(k, i, p).project(camera);
        return [r.left + (v.x + 1) / 2 * r.width, r.top + (1 - v.y) / 2 * r.height];
      }));
    }
    const tips = legs.filter((L) => L.arrow && L.arrow.visible).map((L) => {
      const v = L.tip.clone().project(camera);
      return [r.left + (v.x + 1) / 2 * r.width, r.top + (1 - v.y) / 2 * r.height];
    });
    return {canvas: [r.left, r.top, r.width, r.height], legs: out, arrow_tips: tips};
  }
  function show(k) {
    frame = Math.max(0, Math.min(nF - 1, k));
    place(frame);
    render();
    plots.forEach((p) => drawPlot(p, frame));
    $(".cv-slider").value = String(frame);
    $(".cv-time").textContent = `t = ${t[frame].toFixed(3)} s of ${tEnd.toFixed(3)} s (frame ${frame + 1}/${nF})`;
    state.t = t[frame];
    state.frame = frame;
    state.frames = nF;
    state.feet = Array.from({length: nL}, (_, i) => [pt(frame, i, 3, 0), pt(frame, i, 3, 1), pt(frame, i, 3, 2)]);
    state.screen = screen(frame);
    if (!state.ready) {
      state.ready = true;
      state.first_frame_ms = performance.now();
    }
    writeState();
  }
  function nearest(tt) {
    let a = 0, b = nF - 1;
    while (b - a > 1) { const m = (a + b) >> 1; if (t[m] <= tt) a = m; else b = m; }
    return Math.abs(t[b] - tt) < Math.abs(t[a] - tt) ? b : a;
  }
  function fromHash() {
    const m = /(?:^|[#&])t=([-+0-9.eE]+)/.exec(window.location.hash);
    return m ? nearest(parseFloat(m[1])) : 0;
  }

  // --- controls -------------------------------------------------------------------------------------
  let playing = false, last = null, clock = 0;
  const playBtn = $(".cv-play");
  function setPlaying(on) {
    playing = on;
    playBtn.innerHTML = on ? "&#10074;&#10074;" : "&#9654;";
    if (on) { last = null; clock = frame === nF - 1 ? t[0] : t[frame]; requestAnimationFrame(tick); }
  }
  function tick(now) {
    if (!playing) return;
    if (last !== null) {
      clock += (now - last) / 1000 * parseFloat($(".cv-speed").value);
      if (clock > tEnd) clock = t[0];
      const k = nearest(clock);
      if (k !== frame) show(k);
    }
    last = now;
    requestAnimationFrame(tick);
  }
  playBtn.addEventListener("click", () => setPlaying(!playing));
  $(".cv-back").addEventListener("click", () => { setPlaying(false); show(frame - 1); });
  $(".cv-fwd").addEventListener("click", () => { setPlaying(false); show(frame + 1); });
  $(".cv-slider").addEventListener("input", (e) => { setPlaying(false); show(parseInt(e.target.value, 10)); });
  root.tabIndex = 0;
  root.addEventListener("keydown", (e) => {
    if (e.key === " ") { setPlaying(!playing); e.preventDefault(); }
    else if (e.key === "ArrowLeft") { setPlaying(false); show(frame - 1); e.preventDefault(); }
    else if (e.key === "ArrowRight") { setPlaying(false); show(frame + 1); e.preventDefault(); }
  });
  window.addEventListener("hashchange", () => { setPlaying(false); show(fromHash()); });
  if (window.ResizeObserver) {
    new ResizeObserver(() => { plots.forEach((p) => { p.bg = null; }); show(frame); }).observe(root);
  }
  show(fromHash());
}
