// amfce replay: the 3-D scene and the plots of one or more logged flights, driven by one clock.
//
// Frames. The data's geometry is MuJoCo's (the model `amfce export-mjcf` prints): world W is
// x north, y west, z up; the vehicle's body frame is the paper's FRD frame B at the CoM. The
// log is in the paper's frames: positions in NED (E), attitude as ZYX Euler angles of R_EB.
// p_W = T p_E and R_WB = T R_EB with T = diag(1, -1, -1). three.js draws W directly (z up).
(function () {
  'use strict';

  // ---- errors, kept for the page's self-test ------------------------------------------------
  const errors = [];
  window.addEventListener('error', (e) => errors.push(String(e.message || e)));
  const consoleError = console.error.bind(console);
  console.error = function () {
    errors.push(Array.prototype.map.call(arguments, String).join(' '));
    consoleError.apply(null, arguments);
  };

  let D = null;  // the page's data (parsed in init)
  const $ = (id) => document.getElementById(id);
  const G = 9.80665;  // m/s^2, only for the drawn fall of the crown
  const DEG = 180 / Math.PI;

  // ---- the logs ------------------------------------------------------------------------------
  /** One run: its columns as Float64Arrays by name, schema entries by name. */
  function prepareRun(r) {
    r.col = {};
    r.schema = {};
    r.columns.forEach((name, i) => {
      r.col[name] = Float64Array.from(r.data[i], (v) => (v === null ? NaN : v));  // null: not a number in the log
      r.schema[name] = r.column_schema[i];
    });
    r.t = r.col.t;
    r.n = r.t.length;
    r.enums = {};
    for (const name of r.columns) {
      const v = r.schema[name].values;
      if (!v) continue;
      const m = {};
      v.split(',').forEach((s) => {
        const kv = s.trim().split(' ');
        m[Number(kv[0])] = kv.slice(1).join(' ');
      });
      r.enums[name] = m;
    }
    // The kerf: where the blade first entered the wood (first row in the kerf), along the
    // heading it had then; the release from metrics.json.
    r.kerf = null;
    const contact = r.col.contact;
    if (contact) {
      for (let i = 0; i < r.n; ++i) {
        if (contact[i] >= 1) {
          const pose = poseAt(r, r.t[i]);
          const tip = new THREE.Vector3().fromArray(r.saw.tip_B).applyMatrix4(pose);
          r.kerf = { row: i, t: r.t[i], origin: tip, psi: r.col.psi[i] };
          break;
        }
      }
    }
    r.metrics = null;
    if (r.metrics_text) {
      try {
        r.metrics = JSON.parse(r.metrics_text);
      } catch (e) {
        r.metrics_note = r.name + ': its metrics.json is not JSON (not shown)';
      }
    }
    const cut = r.metrics && r.metrics.cut;
    r.t_release = cut && cut.completed && cut.t_release_s != null ? cut.t_release_s : null;
  }

  /** Index of the last row with t <= time (0 before the first). */
  function rowAt(r, time) {
    let lo = 0, hi = r.n - 1;
    if (time <= r.t[0]) return 0;
    if (time >= r.t[hi]) return hi;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (r.t[mid] <= time) lo = mid; else hi = mid;
    }
    return lo;
  }

  /** Column `name` at `time`, linear between rows (angles along the shorter way). */
  function valueAt(r, name, time, angle) {
    const c = r.col[name];
    if (!c) return NaN;
    const i = rowAt(r, time);
    if (i >= r.n - 1 || time <= r.t[i]) return c[i];
    const a = (time - r.t[i]) / (r.t[i + 1] - r.t[i]);
    let d = c[i + 1] - c[i];
    if (angle) d = Math.atan2(Math.sin(d), Math.cos(d));
    return c[i] + a * d;
  }

  /** World transform of the body frame B at `time`: R_WB = T R_EB, p_W = T p_E. */
  function poseAt(r, time) {
    const phi = valueAt(r, 'phi', time, true), th = valueAt(r, 'theta', time, true), psi = valueAt(r, 'psi', time, true);
    const x = valueAt(r, 'x', time), y = valueAt(r, 'y', time), z = valueAt(r, 'z', time);
    const cf = Math.cos(phi), sf = Math.sin(phi), ct = Math.cos(th), st = Math.sin(th), cp = Math.cos(psi), sp = Math.sin(psi);
    // R_EB = Rz(psi) Ry(theta) Rx(phi)
    const R = [
      [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
      [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
      [-st, ct * sf, ct * cf],
    ];
    const m = new THREE.Matrix4();
    m.set(R[0][0], R[0][1], R[0][2], x,
      -R[1][0], -R[1][1], -R[1][2], -y,
      -R[2][0], -R[2][1], -R[2][2], -z,
      0, 0, 0, 1);
    return m;
  }

  // ---- the scene -----------------------------------------------------------------------------
  function material(rgba) {
    return new THREE.MeshStandardMaterial({
      color: new THREE.Color(rgba[0], rgba[1], rgba[2]), transparent: rgba[3] < 1, opacity: rgba[3],
      roughness: 0.7, metalness: 0.1, side: rgba[3] < 1 ? THREE.DoubleSide : THREE.FrontSide,
    });
  }

  /** A mesh of one MuJoCo geom in its body's frame. */
  function geomMesh(g) {
    const s = g.size;
    let obj;
    const mat = material(g.rgba);
    switch (g.type) {
      case 'plane': {
        const w = s[0] > 0 ? 2 * s[0] : 120, h = s[1] > 0 ? 2 * s[1] : 120;
        obj = new THREE.Mesh(new THREE.PlaneBufferGeometry(w, h), mat);
        const grid = new THREE.GridHelper(Math.min(w, h), Math.min(w, h), 0x557744, 0x66884f);
        grid.rotation.x = Math.PI / 2;
        grid.position.z = 0.002;
        obj.add(grid);
        break;
      }
      case 'sphere':
        obj = new THREE.Mesh(new THREE.SphereBufferGeometry(s[0], 16, 12), mat);
        break;
      case 'ellipsoid':
        obj = new THREE.Mesh(new THREE.SphereBufferGeometry(1, 16, 12), mat);
        obj.scale.set(s[0], s[1], s[2]);
        break;
      case 'capsule': {
        obj = new THREE.Group();
        const c = new THREE.CylinderBufferGeometry(s[0], s[0], 2 * s[1], 16);
        c.rotateX(Math.PI / 2);
        obj.add(new THREE.Mesh(c, mat));
        for (const z of [-s[1], s[1]]) {
          const e = new THREE.Mesh(new THREE.SphereBufferGeometry(s[0], 12, 8), mat);
          e.position.z = z;
          obj.add(e);
        }
        break;
      }
      case 'cylinder': {
        const c = new THREE.CylinderBufferGeometry(s[0], s[0], 2 * s[1], 40);
        c.rotateX(Math.PI / 2);
        obj = new THREE.Mesh(c, mat);
        break;
      }
      case 'box':
        obj = new THREE.Mesh(new THREE.BoxBufferGeometry(2 * s[0], 2 * s[1], 2 * s[2]), mat);
        break;
      default:
        return null;
    }
    obj.position.fromArray(g.pos);
    obj.quaternion.set(g.quat[1], g.quat[2], g.quat[3], g.quat[0]);
    obj.name = g.name;
    return obj;
  }

  /** Two blades across a rotor disc (its geom's local xy plane), turned by the logged speed. */
  function addSpinner(parentMesh, radius, color) {
    const spinner = new THREE.Group();
    const mat = new THREE.MeshStandardMaterial({ color: color, roughness: 0.5 });
    const bar = new THREE.Mesh(new THREE.BoxBufferGeometry(2 * radius * 0.96, radius * 0.09, 0.004), mat);
    spinner.add(bar);
    const bar2 = bar.clone();
    bar2.scale.set(0.25, 1.6, 1);  // the hub
    spinner.add(bar2);
    parentMesh.add(spinner);
    return spinner;
  }

  /** The scene of one run: static geoms, the vehicle, the stem split at the kerf, the kerf. */
  function buildScene(r) {
    const scene = new THREE.Scene();
    scene.background = new THREE.Color(0xc9d8ea);
    scene.add(new THREE.HemisphereLight(0xeef4ff, 0x4a5a3a, 0.75));
    const sun = new THREE.DirectionalLight(0xffffff, 0.7);
    sun.position.set(8, 5, 20);
    scene.add(sun);

    const vehicle = new THREE.Group();
    vehicle.matrixAutoUpdate = false;
    scene.add(vehicle);
    const bodies = { world: scene, vehicle: vehicle };
    r.spinners = [];
    let stem = null;
    for (const g of r.geoms) {
      if (g.name === 'stem') { stem = g; continue; }
      if (g.rgba[3] <= 0) continue;  // the kerf's contact boxes and the parked crown are invisible in the model too
      const parent = bodies[g.body];
      if (!parent) continue;
      const mesh = geomMesh(g);
      if (!mesh) continue;
      parent.add(mesh);
      const spin = r.spin.find((s) => s.geom === g.name);
      if (spin) r.spinners.push({ obj: addSpinner(mesh, g.size[0], g.name === 'blade' ? 0x8a8a92 : 0x223344), column: spin.column, sign: spin.sign, angle: 0 });
    }
    r.vehicle = vehicle;

    // The stem: the stump below the kerf, the crown above it (one piece without a kerf).
    r.crown = null;
    r.kerfMesh = null;
    if (stem) {
      const rho = stem.size[0], top = stem.pos[2] + stem.size[1], base = stem.pos[2] - stem.size[1];
      const bark = material(stem.rgba);
      const cutZ = r.kerf ? Math.min(Math.max(r.kerf.origin.z, base + 0.01), top - 0.01) : top;
      const piece = (z0, z1) => {
        const c = new THREE.CylinderBufferGeometry(rho, rho, z1 - z0, 40);
        c.rotateX(Math.PI / 2);
        const m = new THREE.Mesh(c, bark);
        m.position.set(stem.pos[0], stem.pos[1], 0.5 * (z0 + z1));
        return m;
      };
      scene.add(piece(base, cutZ));
      if (r.kerf) {
        const pivot = new THREE.Group();  // the crown's far bottom edge, about which it topples
        const f = new THREE.Vector3(Math.cos(r.kerf.psi), -Math.sin(r.kerf.psi), 0);  // feed direction in W
        pivot.position.set(stem.pos[0] + rho * f.x, stem.pos[1] + rho * f.y, cutZ);
        const crown = piece(cutZ, top);
        crown.position.sub(pivot.position);
        pivot.add(crown);
        scene.add(pivot);
        r.crown = { pivot: pivot, base: pivot.position.clone(), axis: new THREE.Vector3(-f.y, f.x, 0), height: top - cutZ };
        r.kerfGeom = { center: new THREE.Vector2(stem.pos[0], stem.pos[1]), rho: rho, z: cutZ, f: f, depth: -1 };
        r.kerfMesh = new THREE.Mesh(new THREE.BufferGeometry(), new THREE.MeshBasicMaterial({ color: 0x1a1208 }));
        scene.add(r.kerfMesh);
      } else {
        scene.add(piece(cutZ, top));
      }
    }
    return scene;
  }

  /** The kerf's slot: the branch's cross-section the blade removed (a circular segment of depth
   *  d from the entry side), slightly proud of the bark so that it shows. */
  function updateKerf(r, time) {
    if (!r.kerfMesh) return;
    const k = r.kerfGeom;
    const d = r.col.cut_depth ? Math.max(0, valueAt(r, 'cut_depth', time)) : 0;
    if (Math.abs(d - k.depth) < 5e-4) return;
    k.depth = d;
    r.kerfMesh.visible = d > 1e-4;
    if (!r.kerfMesh.visible) return;
    const rr = k.rho * 1.02;
    const u = Math.min(-k.rho + d, rr);  // the segment's chord, along the feed from the centre
    const shape = new THREE.Shape();
    if (u >= rr - 1e-9) {
      shape.absarc(0, 0, rr, 0, 2 * Math.PI, false);
    } else {
      const a = Math.acos(u / rr);
      shape.moveTo(u, Math.sin(a) * rr);
      shape.absarc(0, 0, rr, a, 2 * Math.PI - a, false);
      shape.lineTo(u, Math.sin(a) * rr);
    }
    const thickness = Math.max(r.saw.kerf, 0.004);
    const geo = new THREE.ExtrudeBufferGeometry(shape, { depth: thickness, bevelEnabled: false, curveSegments: 24 });
    geo.translate(0, 0, -0.5 * thickness);
    r.kerfMesh.geometry.dispose();
    r.kerfMesh.geometry = geo;
    // Shape coordinates: x along the feed from the stem's axis, y across it (left of the feed).
    const m = new THREE.Matrix4().makeBasis(k.f, new THREE.Vector3(-k.f.y, k.f.x, 0), new THREE.Vector3(0, 0, 1));
    m.setPosition(k.center.x, k.center.y, k.z);
    r.kerfMesh.matrixAutoUpdate = false;
    r.kerfMesh.matrix.copy(m);
  }

  /** The crown after the release: drawn falling freely to the ground and toppling away from the
   *  vehicle (the log does not carry the crown's motion; this is an illustration). */
  function updateCrown(r, time) {
    if (!r.crown) return;
    const c = r.crown;
    let drop = 0, tilt = 0;
    if (r.t_release != null && time > r.t_release) {
      const tau = time - r.t_release, fallTime = Math.sqrt(2 * c.base.z / G);
      drop = tau < fallTime ? 0.5 * G * tau * tau : c.base.z;
      if (tau > fallTime) tilt = Math.min(Math.PI / 2, 1.5 * (tau - fallTime) * (tau - fallTime) + 0.4 * (tau - fallTime));
    }
    c.pivot.position.set(c.base.x, c.base.y, c.base.z - drop);
    c.pivot.quaternion.setFromAxisAngle(c.axis, tilt);
  }

  // ---- plots ---------------------------------------------------------------------------------
  const plots = [];

  function plotSpecs(single) {
    if (single) {
      return [
        { title: 'position error, truth - reference (cm)', series: [['x error', (r, i) => 100 * (r.col.x[i] - r.col.x_ref[i])], ['y error', (r, i) => 100 * (r.col.y[i] - r.col.y_ref[i])], ['z error', (r, i) => 100 * (r.col.z[i] - r.col.z_ref[i])]] },
        { title: 'attitude (deg)', series: [['roll', (r, i) => DEG * r.col.phi[i]], ['pitch', (r, i) => DEG * r.col.theta[i]], ['yaw', (r, i) => DEG * r.col.psi[i]]] },
        { title: 'rotor speeds (rad/s)', series: [1, 2, 3, 4, 5, 6].map((k) => [(k <= 4 ? 'rotor ' : 'duct ') + k, (r, i) => r.col['w' + k][i]]) },
        { title: 'saw speed (rad/s)', series: [['true', (r, i) => r.col.saw_speed[i]], ['ESC reading', (r, i) => (r.col.saw_speed_esc ? r.col.saw_speed_esc[i] : NaN)]] },
        { title: "the branch's force on the vehicle at the saw, B (N)", series: forceSeries() },
        { title: 'cut depth (mm) and progress (%)', series: [['depth', (r, i) => 1000 * r.col.cut_depth[i]], ['progress', (r, i) => 100 * r.col.cut_progress[i]]] },
      ];
    }
    return [
      { title: '|position error| (cm)', per: (r, i) => 100 * Math.hypot(r.col.x[i] - r.col.x_ref[i], r.col.y[i] - r.col.y_ref[i], r.col.z[i] - r.col.z_ref[i]) },
      { title: 'roll (deg)', per: (r, i) => DEG * r.col.phi[i] },
      { title: 'pitch (deg)', per: (r, i) => DEG * r.col.theta[i] },
      { title: 'fastest main rotor (rad/s)', per: (r, i) => Math.max(r.col.w1[i], r.col.w2[i], r.col.w3[i], r.col.w4[i]) },
      { title: 'saw speed (rad/s)', per: (r, i) => r.col.saw_speed[i] },
      { title: "|branch's force at the saw| (N)", per: (r, i) => (r.col.fsaw_x ? Math.hypot(r.col.fsaw_x[i], r.col.fsaw_y[i], r.col.fsaw_z[i]) : NaN) },
    ];
  }

  function forceSeries() {
    return [['X_B (feed)', (r, i) => (r.col.fsaw_x ? r.col.fsaw_x[i] : NaN)], ['Y_B', (r, i) => (r.col.fsaw_y ? r.col.fsaw_y[i] : NaN)],
      ['Z_B', (r, i) => (r.col.fsaw_z ? r.col.fsaw_z[i] : NaN)]];
  }

  function clearPlots() {
    for (const p of plots) p.g.destroy();
    plots.length = 0;
    $('plot-pane').innerHTML = '';
  }

  function makePlot(title, labels, rows, timeOf) {
    const box = document.createElement('div');
    box.className = 'plot';
    const h = document.createElement('h3');
    h.textContent = title;
    const graph = document.createElement('div');
    graph.className = 'graph';
    const legend = document.createElement('div');
    legend.className = 'legend';
    const cursor = document.createElement('div');
    cursor.className = 'cursor';
    box.append(h, graph, legend, cursor);
    $('plot-pane').appendChild(box);
    const g = new Dygraph(graph, rows, {
      labels: labels, legend: 'always', labelsDiv: legend, labelsSeparateLines: false, strokeWidth: 1.2,
      axisLabelFontSize: 11, xLabelHeight: 0, connectSeparatedPoints: false,
      axes: { y: { pixelsPerLabel: 18, axisLabelWidth: 44 } },
      clickCallback: (e, x) => seek(x),
      valueFormatter: (v) => (typeof v === 'number' ? (Math.abs(v) >= 100 ? v.toFixed(0) : v.toPrecision(3)) : v),
    });
    plots.push({ g: g, box: box, graph: graph, cursor: cursor, timeOf: timeOf });
  }

  /** The plot of any one log column, chosen in its own menu (units from the log's schema). */
  function customPlot(side) {
    const first = D.runs[side ? 0 : state.run];
    const name = first.col[state.custom] ? state.custom : 'cut_depth';
    const runs = side ? D.runs : [first];
    let longest = runs[0];
    for (const r of runs) if (r.n > longest.n) longest = r;
    const rows = new Array(longest.n);
    for (let i = 0; i < longest.n; ++i) {
      const t = longest.t[i];
      const row = [t];
      for (const r of runs) {
        const c = r.col[name];
        const v = c && t <= r.t[r.n - 1] + 1e-9 && t >= r.t[0] - 1e-9 ? c[r === longest ? i : rowAt(r, t + 1e-9)] : NaN;
        row.push(Number.isFinite(v) ? v : null);
      }
      rows[i] = row;
    }
    const sc = first.schema[name] || {};
    makePlot('column', ['t (s)'].concat(side ? runs.map((r) => r.name) : [name]), rows);
    const box = plots[plots.length - 1].box;
    const h = box.querySelector('h3');
    h.textContent = '';
    const sel = document.createElement('select');
    sel.id = 'custom-column';
    for (const c of first.columns) {
      if (c === 't') continue;
      const o = document.createElement('option');
      o.value = c;
      o.textContent = c;
      sel.appendChild(o);
    }
    sel.value = name;
    sel.addEventListener('change', (e) => { state.custom = e.target.value; buildPlots(); draw(); });
    const what = document.createElement('span');
    what.textContent = ' ' + (sc.unit && sc.unit !== '-' ? '(' + sc.unit + (sc.frame && sc.frame !== '-' ? ', ' + sc.frame : '') + ') ' : '') +
      (sc.meaning || '') + (sc.values ? ': ' + sc.values : '');
    h.append('any column: ', sel, what);
  }

  function buildPlots() {
    clearPlots();
    buildStandardPlots();
    customPlot(state.layout === 'side' && D.runs.length > 1);
  }

  function buildStandardPlots() {
    const side = state.layout === 'side' && D.runs.length > 1;
    if (!side) {
      const r = D.runs[state.run];
      for (const spec of plotSpecs(true)) {
        const rows = new Array(r.n);
        for (let i = 0; i < r.n; ++i) {
          const row = [r.t[i]];
          for (const s of spec.series) {
            const v = s[1](r, i);
            row.push(Number.isFinite(v) ? v : null);
          }
          rows[i] = row;
        }
        makePlot(spec.title, ['t (s)'].concat(spec.series.map((s) => s[0])), rows);
      }
      return;
    }
    // Side by side: one series per run on the longest run's times.
    let longest = D.runs[0];
    for (const r of D.runs) if (r.n > longest.n) longest = r;
    for (const spec of plotSpecs(false)) {
      const rows = new Array(longest.n);
      for (let i = 0; i < longest.n; ++i) {
        const t = longest.t[i];
        const row = [t];
        for (const r of D.runs) {
          if (t > r.t[r.n - 1] + 1e-9 || t < r.t[0] - 1e-9) { row.push(null); continue; }
          const v = spec.per(r, rowAt(r, t + 1e-9));
          row.push(Number.isFinite(v) ? v : null);
        }
        rows[i] = row;
      }
      makePlot(spec.title, ['t (s)'].concat(D.runs.map((r) => r.name)), rows);
    }
  }

  function updateCursors(time) {
    placeCursors(time);
    for (const p of plots) {
      const row = nearestRow(p.g, time);
      if (row >= 0) p.g.setSelection(row);
    }
  }

  function placeCursors(time) {
    for (const p of plots) {
      const area = p.g.getArea();
      const x = p.g.toDomXCoord(time);
      const visible = Number.isFinite(x) && x >= area.x && x <= area.x + area.w;
      p.cursor.style.display = visible ? 'block' : 'none';
      if (!visible) continue;
      p.cursor.style.left = (p.graph.offsetLeft + x) + 'px';
      p.cursor.style.top = (p.graph.offsetTop + area.y) + 'px';
      p.cursor.style.height = area.h + 'px';
    }
  }

  function nearestRow(g, time) {
    const n = g.numRows();
    if (n === 0) return -1;
    let lo = 0, hi = n - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (g.getValue(mid, 0) <= time) lo = mid; else hi = mid;
    }
    return Math.abs(g.getValue(hi, 0) - time) < Math.abs(g.getValue(lo, 0) - time) ? hi : lo;
  }

  // ---- the clock, the controls, the cameras --------------------------------------------------
  const state = { time: 0, playing: false, speed: 1, camera: 'follow', run: 0, layout: 'one', last: null, custom: 'cut_depth' };
  let renderer = null, camera = null, controls = null;
  let followPrev = null;
  let t0 = 0, t1 = 0;  // s, the first and last logged time of all runs

  function seek(time) {
    state.time = Math.min(Math.max(time, t0), t1);
    $('slider').value = state.time;
    draw();
  }

  function statusText(r, time) {
    const i = rowAt(r, time);
    const e = (name) => (r.col[name] ? (r.enums[name] && r.enums[name][r.col[name][i]] !== undefined ? r.enums[name][r.col[name][i]] : r.col[name][i]) : '-');
    const lines = [
      r.name + '  t = ' + r.t[i].toFixed(2) + ' s',
      'phase ' + e('phase') + ', mode ' + e('mode'),
      'contact ' + e('contact') + (r.col.contact_detected ? ', detected ' + (r.col.contact_detected[i] ? 'yes' : 'no') : ''),
      'cut ' + (100 * (r.col.cut_progress ? r.col.cut_progress[i] : 0)).toFixed(1) + ' %, saw ' + (r.col.saw_speed ? r.col.saw_speed[i].toFixed(0) : '-') + ' rad/s',
      'roll ' + (DEG * r.col.phi[i]).toFixed(2) + ' deg, pitch ' + (DEG * r.col.theta[i]).toFixed(2) + ' deg',
    ];
    return lines.join('\n');
  }

  function cells() {
    const side = state.layout === 'side' && D.runs.length > 1;
    const list = side ? D.runs.map((r, k) => k) : [state.run];
    const cols = Math.ceil(Math.sqrt(list.length)), rows = Math.ceil(list.length / cols);
    const canvas = renderer.domElement;
    const W = canvas.clientWidth, H = canvas.clientHeight;
    return list.map((k, j) => ({
      run: D.runs[k], x: (j % cols) * W / cols, y: Math.floor(j / cols) * H / rows, w: W / cols, h: H / rows,
    }));
  }

  function focusRun() { return D.runs[state.run]; }

  function vehiclePosition(r) {
    return new THREE.Vector3().setFromMatrixPosition(r.vehicle.matrix);
  }

  /** What the cameras look at: midway between the CoM and the saw's tip (the cut in view). */
  function lookPoint(r) {
    const tip = new THREE.Vector3().fromArray(r.saw.tip_B).applyMatrix4(r.vehicle.matrix);
    return state.camera === 'saw' ? tip : vehiclePosition(r).add(tip).multiplyScalar(0.5);
  }

  function draw() {
    const time = state.time;
    $('clock').textContent = time.toFixed(2) + ' s';
    for (const r of D.runs) {
      if (!r.vehicle) continue;
      r.vehicle.matrix.copy(poseAt(r, time));
      r.vehicle.matrixWorldNeedsUpdate = true;
      for (const s of r.spinners) {
        // The rotor's angle: its logged speed integrated (trapezoid) up to `time`.
        s.obj.rotation.z = s.sign * integral(r, s.column, time);
      }
      updateKerf(r, time);
      updateCrown(r, time);
    }
    $('status').textContent = statusText(focusRun(), time);
    if (renderer) renderScene();
    updateCursors(time);
  }

  /** The integral of column `name` from the log's start to `time` (rad for a speed in rad/s),
   *  from cumulative sums computed once. */
  function integral(r, name, time) {
    r.cum = r.cum || {};
    let c = r.cum[name];
    if (!c) {
      const w = r.col[name];
      c = new Float64Array(r.n);
      for (let i = 1; i < r.n; ++i) c[i] = c[i - 1] + 0.5 * (w[i] + w[i - 1]) * (r.t[i] - r.t[i - 1]);
      r.cum[name] = c;
    }
    const i = rowAt(r, time);
    return (c[i] + r.col[name][i] * Math.max(0, time - r.t[i])) % (2 * Math.PI);
  }

  function renderScene() {
    const canvas = renderer.domElement;
    const W = canvas.clientWidth, H = canvas.clientHeight;
    if (canvas.width !== Math.floor(W * renderer.getPixelRatio()) || canvas.height !== Math.floor(H * renderer.getPixelRatio())) {
      renderer.setSize(W, H, false);
    }
    const focus = focusRun();
    const p = lookPoint(focus);
    if (state.camera === 'follow' || state.camera === 'saw') {
      if (followPrev) {
        const d = p.clone().sub(followPrev);
        camera.position.add(d);
        controls.target.add(d);
      }
      followPrev = p.clone();
      controls.update();
    } else if (state.camera === 'chase') {
      const psi = valueAt(focus, 'psi', state.time, true);
      const f = new THREE.Vector3(Math.cos(psi), -Math.sin(psi), 0);
      camera.position.copy(p).addScaledVector(f, -4.0).add(new THREE.Vector3(0, 0, 1.6));
      camera.lookAt(p.clone().addScaledVector(f, 1.5));
    } else {
      controls.update();
    }
    renderer.setScissorTest(true);
    const labels = $('labels');
    labels.innerHTML = '';
    const list = cells();
    const offset = camera.position.clone().sub(controls.target);
    const base = camera.position.clone(), baseTarget = controls.target.clone();
    for (const c of list) {
      renderer.setViewport(c.x, H - c.y - c.h, c.w, c.h);
      renderer.setScissor(c.x, H - c.y - c.h, c.w, c.h);
      camera.aspect = c.w / c.h;
      camera.updateProjectionMatrix();
      if (list.length > 1 && state.camera !== 'orbit' && c.run !== focus) {
        // Each cell follows its own vehicle at the focus cell's offset.
        const q = lookPoint(c.run);
        const target = state.camera === 'chase' ? q : q.clone().add(baseTarget.clone().sub(p));
        camera.position.copy(target).add(state.camera === 'chase' ? base.clone().sub(p) : offset);
        camera.lookAt(state.camera === 'chase' ? q : target);
      }
      renderer.render(c.run.scene, camera);
      camera.position.copy(base);
      if (state.camera !== 'chase') camera.lookAt(baseTarget);
      if (list.length > 1) {
        const div = document.createElement('div');
        div.textContent = c.run.name;
        div.style.left = (c.x + 6) + 'px';
        div.style.top = (c.y + 6) + 'px';
        labels.appendChild(div);
      }
    }
    renderer.setScissorTest(false);
  }

  function resetCamera() {
    const r = focusRun();
    const p = lookPoint(r);
    const target = r.kerf ? r.kerf.origin.clone() : p.clone();
    if (state.camera === 'follow' || state.camera === 'saw') target.copy(p);
    controls.target.copy(target);
    const psi = valueAt(r, 'psi', state.time, true);
    const f = new THREE.Vector3(Math.cos(psi), -Math.sin(psi), 0);
    // Behind, to the left of and above the vehicle, the saw and the branch ahead in view.
    const k = state.camera === 'saw' ? 0.16 : 1.35;  // the saw's close-up, or the whole vehicle
    camera.position.copy(target).addScaledVector(f, -3.4 * k).add(new THREE.Vector3(-f.y * 3.2 * k, f.x * 3.2 * k, 1.9 * k));
    followPrev = state.camera === 'follow' || state.camera === 'saw' ? p.clone() : null;
    controls.enabled = state.camera !== 'chase';
    controls.update();
  }

  function tick(now) {
    if (state.playing) {
      if (state.last != null) {
        state.time += state.speed * (now - state.last) / 1000;
        if (state.time >= t1) { state.time = t1; setPlaying(false); }
        $('slider').value = state.time;
      }
      state.last = now;
      draw();
    } else {
      // Orbiting while paused, and the cursors kept on their plots through a layout change.
      if (renderer && state.camera !== 'chase') renderScene();
      placeCursors(state.time);
    }
    requestAnimationFrame(tick);
  }

  function setPlaying(on) {
    state.playing = on;
    state.last = null;
    $('play').innerHTML = on ? '&#10074;&#10074;' : '&#9654;';
    if (on && state.time >= t1) state.time = t0;
  }

  // ---- start ---------------------------------------------------------------------------------
  function init() {
    D = JSON.parse(document.getElementById('amfce-data').textContent);
    for (const r of D.runs) prepareRun(r);
    t0 = Math.min.apply(null, D.runs.map((r) => r.t[0]));
    t1 = Math.max.apply(null, D.runs.map((r) => r.t[r.n - 1]));
    $('title').textContent = 'amfce replay: ' + D.source;
    document.title = 'amfce replay: ' + D.source;
    $('foot').textContent = D.made_by + '. ' + D.runs.length + (D.runs.length === 1 ? ' run' : ' runs') +
      '. The vehicle, rotors, saw and branch are the MuJoCo model of each run\'s parameters; the crown\'s fall after the release is drawn, not simulated.' +
      D.runs.filter((r) => r.metrics_note).map((r) => ' ' + r.metrics_note + '.').join('');
    const slider = $('slider');
    slider.min = t0;
    slider.max = t1;
    slider.step = 'any';  // every run's own times, and the last one, are reachable
    slider.addEventListener('input', () => { seek(Number(slider.value)); });
    $('play').addEventListener('click', () => setPlaying(!state.playing));
    $('speed').addEventListener('change', (e) => { state.speed = Number(e.target.value); });
    $('camera').addEventListener('change', (e) => { state.camera = e.target.value; if (renderer) resetCamera(); draw(); });
    const runSel = $('run');
    D.runs.forEach((r, k) => {
      const o = document.createElement('option');
      o.value = k;
      o.textContent = r.name;
      runSel.appendChild(o);
    });
    runSel.addEventListener('change', (e) => { state.run = Number(e.target.value); buildPlots(); if (renderer) resetCamera(); draw(); });
    $('layout').addEventListener('change', (e) => { state.layout = e.target.value; buildPlots(); draw(); });
    if (D.runs.length < 2) { $('run-box').style.display = 'none'; $('layout-box').style.display = 'none'; }
    window.addEventListener('keydown', (e) => {
      if (e.target.tagName === 'SELECT' || e.target.tagName === 'INPUT' && e.target.type !== 'range') return;
      if (e.code === 'Space') { setPlaying(!state.playing); e.preventDefault(); }
      if (e.target.type === 'range') return;  // the focused slider steps itself
      if (e.code === 'ArrowRight') seek(state.time + 0.1);
      if (e.code === 'ArrowLeft') seek(state.time - 0.1);
    });

    // Options in the address: #t=31.5&camera=orbit&layout=side&run=1&play=1&selftest=5,30,40
    const opts = {};
    location.hash.replace(/^#/, '').split('&').forEach((kv) => { const p = kv.split('='); if (p[0]) opts[p[0]] = decodeURIComponent(p[1] || ''); });
    if (opts.camera && ['orbit', 'follow', 'saw', 'chase'].includes(opts.camera)) { state.camera = opts.camera; $('camera').value = opts.camera; }
    if (opts.layout === 'side' && D.runs.length > 1) { state.layout = 'side'; $('layout').value = 'side'; }
    if (opts.column) state.custom = opts.column;
    const runIndex = Number(opts.run);
    if (opts.run !== undefined && Number.isInteger(runIndex) && runIndex >= 0 && runIndex < D.runs.length) {
      state.run = runIndex;
      runSel.value = state.run;
    }
    state.time = t0;

    try {
      renderer = new THREE.WebGLRenderer({ canvas: $('scene'), antialias: true, preserveDrawingBuffer: true });
      renderer.setPixelRatio(window.devicePixelRatio || 1);
    } catch (e) {
      renderer = null;
      $('scene-pane').insertAdjacentHTML('beforeend', '<p style="position:absolute;top:40%;width:100%;text-align:center">WebGL is not available in this browser: the plots work, the 3-D view does not.</p>');
    }
    for (const r of D.runs) r.scene = buildScene(r);
    if (renderer) {
      camera = new THREE.PerspectiveCamera(45, 1, 0.05, 400);
      camera.up.set(0, 0, 1);
      controls = new THREE.OrbitControls(camera, renderer.domElement);
      controls.enableDamping = false;
    }
    buildPlots();
    draw();
    if (renderer) resetCamera();
    seek(opts.t !== undefined && Number.isFinite(Number(opts.t)) ? Number(opts.t) : t0);
    if (opts.selftest) selfTest(opts.selftest.split(',').map(Number));
    if (opts.play === '1') setPlaying(true);
    requestAnimationFrame(tick);
  }

  // ---- self-test: what a browser test reads back from the page ------------------------------
  function selfTest(times) {
    const out = { errors: errors, webgl: !!renderer, plots: plots.length, plot_rows: plots.map((p) => p.g.numRows()), samples: [] };
    const slider = $('slider');
    for (const t of times) {
      // As a user would: the slider moves, its input event seeks.
      slider.value = t;
      slider.dispatchEvent(new Event('input'));
      const r = D.runs[state.run];
      const p = vehiclePosition(r);
      const el = r.vehicle.matrix.elements;  // column-major
      const R_WB = [[el[0], el[4], el[8]], [el[1], el[5], el[9]], [el[2], el[6], el[10]]];
      out.samples.push({ t_requested: t, t: state.time, run: r.name, p_W: [p.x, p.y, p.z], R_WB: R_WB, clock: $('clock').textContent });
    }
    if (renderer) {
      const gl = renderer.getContext();
      const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
      const px = new Uint8Array(w * h * 4);
      gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
      const bg = [0xc9, 0xd8, 0xea];
      let differ = 0;
      const colours = new Set();
      for (let i = 0; i < px.length; i += 4) {
        if (Math.abs(px[i] - bg[0]) + Math.abs(px[i + 1] - bg[1]) + Math.abs(px[i + 2] - bg[2]) > 24) ++differ;
        colours.add((px[i] >> 4) << 8 | (px[i + 1] >> 4) << 4 | (px[i + 2] >> 4));
      }
      out.canvas = { width: w, height: h, non_background_fraction: differ / (w * h), colours: colours.size };
    }
    out.errors = errors.slice();
    $('selftest').textContent = JSON.stringify(out);
    document.title = 'amfce replay selftest done';
  }

  try {
    init();
  } catch (e) {
    errors.push('init: ' + (e && e.stack ? e.stack : e));
    $('selftest').textContent = JSON.stringify({ errors: errors });
    $('scene-pane').insertAdjacentHTML('beforeend', '<p style="position:absolute;top:40%;width:100%;text-align:center">' +
      'The page could not start: ' + String(e).replace(/</g, '&lt;') + '</p>');
    throw e;
  }
})();
