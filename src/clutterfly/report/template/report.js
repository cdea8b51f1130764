// clutterfly report: the 3-D scene (three.js) and the plots (plotly.js), drawn from the JSON
// blob in #clutterfly-data. Layout of the blob: docs/report.md.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const data = JSON.parse(document.getElementById('clutterfly-data').textContent);
const body = document.body;
const COLORS = {
  obstacle: '#cbd5e1',
  inflation: '#f59e0b',
  plan: '#38bdf8',
  flight: '#fb923c',
  start: '#22c55e',
  goal: '#ef4444',
  waypoint: '#facc15',
  bounds: '#64748b',
};
const PLOT = { plan: '#0284c7', flight: '#ea580c', rotors: ['#2563eb', '#16a34a', '#9333ea', '#db2777'] };

function fail(where, error) {
  const text = where + ': ' + (error && error.stack ? error.stack : String(error));
  window.clutterflyErrors.push(text);
  document.getElementById('report-errors').textContent = window.clutterflyErrors.join('\n');
  console.error(text);
}

// ---------------------------------------------------------------- 3-D scene
function geometryOf(mesh) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(mesh.vertices, 3));
  g.setIndex(mesh.triangles);
  g.computeVertexNormals();
  g.computeBoundingSphere();
  return g;
}

// One triangle mesh of many (the same format as geometryOf() takes).
function mergedMesh(bodies) {
  let nv = 0;
  let nt = 0;
  for (const b of bodies) { nv += b.vertices.length; nt += b.triangles.length; }
  const vertices = new Float32Array(nv);
  const triangles = new Uint32Array(nt);
  let v = 0;
  let t = 0;
  for (const b of bodies) {
    const base = v / 3;
    vertices.set(b.vertices, v);
    for (let i = 0; i < b.triangles.length; ++i) triangles[t + i] = b.triangles[i] + base;
    v += b.vertices.length;
    t += b.triangles.length;
  }
  return { vertices, triangles: new THREE.BufferAttribute(triangles, 1) };
}

// Axis-aligned boxes (xmin, ymin, zmin, xmax, ymax, zmax each) grown by `grow`: one instanced
// unit cube, so 10^5 boxes are one draw call.
function boxInstances(flat, grow, material) {
  const n = flat.length / 6;
  const mesh = new THREE.InstancedMesh(new THREE.BoxGeometry(1, 1, 1), material, n);
  const m = new THREE.Matrix4();
  for (let i = 0; i < n; ++i) {
    const o = 6 * i;
    m.makeScale(flat[o + 3] - flat[o] + 2 * grow, flat[o + 4] - flat[o + 1] + 2 * grow,
                flat[o + 5] - flat[o + 2] + 2 * grow);
    m.setPosition((flat[o] + flat[o + 3]) / 2, (flat[o + 1] + flat[o + 4]) / 2, (flat[o + 2] + flat[o + 5]) / 2);
    mesh.setMatrixAt(i, m);
  }
  mesh.instanceMatrix.needsUpdate = true;
  mesh.computeBoundingSphere();
  return mesh;
}

function regionColor(i) {
  return new THREE.Color().setHSL((0.58 + i * 0.618034) % 1.0, 0.75, 0.6);
}

function trackPoints(track, maxPoints) {
  const n = track.t.length;
  const step = Math.max(1, Math.ceil(n / maxPoints));
  const points = [];
  for (let i = 0; i < n; i += step) points.push(new THREE.Vector3(track.x[i], track.y[i], track.z[i]));
  if ((n - 1) % step !== 0) points.push(new THREE.Vector3(track.x[n - 1], track.y[n - 1], track.z[n - 1]));
  return points;
}

function tube(track, color, radius) {
  const points = trackPoints(track, 700);
  if (points.length < 2) return null;
  const curve = new THREE.CatmullRomCurve3(points, false, 'centripetal');
  const geometry = new THREE.TubeGeometry(curve, Math.min(points.length * 3, 2100), radius, 8, false);
  const material = new THREE.MeshStandardMaterial({ color, roughness: 0.45, metalness: 0.05,
                                                   emissive: color, emissiveIntensity: 0.25 });
  return new THREE.Mesh(geometry, material);
}

function positionAt(track, t) {
  const ts = track.t;
  if (t <= ts[0]) return new THREE.Vector3(track.x[0], track.y[0], track.z[0]);
  const n = ts.length;
  if (t >= ts[n - 1]) return new THREE.Vector3(track.x[n - 1], track.y[n - 1], track.z[n - 1]);
  let lo = 0, hi = n - 1;
  while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (ts[mid] <= t) lo = mid; else hi = mid; }
  const a = (t - ts[lo]) / Math.max(ts[hi] - ts[lo], 1e-12);
  return new THREE.Vector3(track.x[lo] + a * (track.x[hi] - track.x[lo]),
                           track.y[lo] + a * (track.y[hi] - track.y[lo]),
                           track.z[lo] + a * (track.z[hi] - track.z[lo]));
}

function measureCanvas(renderer) {
  // Reads back the drawn frame (preserveDrawingBuffer) to tell a real picture from a blank one.
  const gl = renderer.getContext();
  const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
  const pixels = new Uint8Array(w * h * 4);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
  const colors = new Set();
  let sum = 0, sum2 = 0, count = 0;
  for (let y = 0; y < h; y += 3) {
    for (let x = 0; x < w; x += 3) {
      const k = 4 * (y * w + x);
      const lum = 0.2126 * pixels[k] + 0.7152 * pixels[k + 1] + 0.0722 * pixels[k + 2];
      sum += lum; sum2 += lum * lum; count++;
      colors.add((pixels[k] >> 3) << 10 | (pixels[k + 1] >> 3) << 5 | (pixels[k + 2] >> 3));
    }
  }
  const mean = sum / count;
  return { colors: colors.size, std: Math.sqrt(Math.max(0, sum2 / count - mean * mean)), width: w, height: h };
}

function buildScene() {
  const container = document.getElementById('scene');
  const message = document.getElementById('scene-message');
  const s = data.scene;
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (error) {
    message.textContent = 'The 3-D view needs WebGL, which this browser did not provide. The plots below do not.';
    body.dataset.scene = 'no-webgl';
    return;
  }
  message.remove();
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.setSize(container.clientWidth, container.clientHeight);
  container.appendChild(renderer.domElement);

  const scene = new THREE.Scene();
  scene.background = new THREE.Color('#0b1220');
  scene.fog = null;
  const lo = new THREE.Vector3(...s.bounds.min), hi = new THREE.Vector3(...s.bounds.max);
  const center = lo.clone().add(hi).multiplyScalar(0.5);
  const extent = hi.clone().sub(lo);
  const size = Math.max(extent.x, extent.y, extent.z, 1e-3);

  scene.add(new THREE.HemisphereLight('#e0f2fe', '#1e293b', 1.6));
  const sun = new THREE.DirectionalLight('#ffffff', 1.6);
  sun.position.set(center.x - size, center.y - 2 * size, center.z + 3 * size);
  scene.add(sun);
  const fill = new THREE.DirectionalLight('#93c5fd', 0.6);
  fill.position.set(center.x + 2 * size, center.y + size, center.z + size);
  scene.add(fill);

  const layers = [];
  function layer(key, label, color, checked) {
    const group = new THREE.Group();
    group.name = key;
    scene.add(group);
    group.visible = checked;
    layers.push({ key, label, color, group, checked });
    return group;
  }

  // Floor grid and world bounds.
  const frame = layer('bounds', 'Bounds and floor', COLORS.bounds, true);
  const grid = new THREE.GridHelper(size * 1.2, 12, '#334155', '#1e293b');
  grid.rotation.x = Math.PI / 2;
  grid.position.set(center.x, center.y, lo.z);
  frame.add(grid);
  frame.add(new THREE.Box3Helper(new THREE.Box3(lo, hi), new THREE.Color(COLORS.bounds)));
  const axes = new THREE.AxesHelper(size * 0.12);
  axes.position.copy(lo);
  frame.add(axes);

  const boxes = s.boxes || [];
  const boxCount = boxes.length / 6;
  const obstacles = layer('obstacles', 'Obstacles (' + (s.obstacles.length + boxCount) + ')', COLORS.obstacle, true);
  const obstacleMaterial = new THREE.MeshStandardMaterial({ color: COLORS.obstacle, roughness: 0.7,
                                                           metalness: 0.1, flatShading: true });
  const inflation = layer('inflation', 'Inflation by the vehicle radius', COLORS.inflation, true);
  const inflationMaterial = new THREE.MeshStandardMaterial({ color: COLORS.inflation, transparent: true,
    opacity: 0.10, depthWrite: false, side: THREE.DoubleSide, flatShading: true });
  // Many obstacles (maps): one merged geometry, no edges; few: a named mesh each, with edges.
  const merge = s.obstacles.length > 200;
  const addBodies = (group, bodies, material, edgeColor, edgeOpacity) => {
    if (merge) {
      if (bodies.length > 0) group.add(new THREE.Mesh(geometryOf(mergedMesh(bodies)), material));
      return;
    }
    for (const o of bodies) {
      const g = geometryOf(o);
      const m = new THREE.Mesh(g, material);
      m.name = o.name;
      group.add(m);
      group.add(new THREE.LineSegments(new THREE.EdgesGeometry(g, 25),
        new THREE.LineBasicMaterial({ color: edgeColor, transparent: true, opacity: edgeOpacity })));
    }
  };
  addBodies(obstacles, s.obstacles, obstacleMaterial, '#f8fafc', 0.35);
  addBodies(inflation, s.inflated, inflationMaterial, COLORS.inflation, 0.12);
  if (boxCount > 0) {
    obstacles.add(boxInstances(boxes, 0.0, obstacleMaterial));
    inflation.add(boxInstances(boxes, s.vehicle_radius, inflationMaterial));
  }

  // Regions: the ones the plan uses are shown, the others (often many) on demand.
  const used = s.regions.filter((r) => r.used);
  const unused = s.regions.filter((r) => !r.used);
  const drawRegions = (group, list, opacity, edgeOpacity) => list.forEach((r) => {
    const g = geometryOf(r);
    const color = regionColor(s.regions.indexOf(r));
    group.add(new THREE.Mesh(g, new THREE.MeshBasicMaterial({ color, transparent: true, opacity,
                                                              depthWrite: false, side: THREE.DoubleSide })));
    group.add(new THREE.LineSegments(new THREE.EdgesGeometry(g, 1),
      new THREE.LineBasicMaterial({ color, transparent: true, opacity: edgeOpacity })));
  });
  if (used.length) {
    drawRegions(layer('regions', 'Regions the plan uses (' + used.length + ')', '#a78bfa', true), used, 0.06, 0.6);
  }
  if (unused.length) {
    drawRegions(layer('other-regions', 'Other IRIS regions (' + unused.length + ')', '#64748b', !used.length),
                unused, 0.03, 0.3);
  }

  const marks = layer('mission', 'Start, goal, waypoints', COLORS.start, true);
  const markRadius = Math.max(s.vehicle_radius * 0.35, size * 0.006);
  const sphere = new THREE.SphereGeometry(markRadius, 24, 16);
  const addMark = (p, color) => {
    const m = new THREE.Mesh(sphere, new THREE.MeshStandardMaterial({ color, emissive: color, emissiveIntensity: 0.5 }));
    m.position.set(...p);
    marks.add(m);
  };
  addMark(s.start, COLORS.start);
  addMark(s.goal, COLORS.goal);
  for (const w of s.waypoints) addMark(w, COLORS.waypoint);

  const tubeRadius = Math.max(size * 0.004, 0.003);
  if (data.planned) {
    const plan = layer('plan', 'Planned trajectory', COLORS.plan, true);
    const t = tube(data.planned, COLORS.plan, tubeRadius);
    if (t) plan.add(t);
  }
  let replay = data.flown.length ? data.flown[0] : data.planned;
  if (data.flown.length) {
    const flight = layer('flight', 'Simulated flight' + (data.flown.length > 1 ? 's' : ''), COLORS.flight, true);
    data.flown.forEach((track, i) => {
      const t = tube(track, COLORS.flight, tubeRadius * (i === 0 ? 0.8 : 0.45));
      if (t) flight.add(t);
    });
  }
  let vehicle = null;
  let clock = null;
  if (replay && replay.t.length > 1) {
    const v = layer('vehicle', 'Vehicle (replay)', '#e2e8f0', true);
    vehicle = new THREE.Mesh(new THREE.SphereGeometry(Math.max(s.vehicle_radius, size * 0.004), 24, 16),
      new THREE.MeshStandardMaterial({ color: '#e2e8f0', transparent: true, opacity: 0.35, depthWrite: false }));
    vehicle.add(new THREE.Mesh(new THREE.SphereGeometry(markRadius * 0.6, 12, 8),
      new THREE.MeshBasicMaterial({ color: '#ffffff' })));
    v.add(vehicle);
    clock = document.createElement('div');
    clock.className = 'clock';
    container.appendChild(clock);
  }

  const camera = new THREE.PerspectiveCamera(40, container.clientWidth / container.clientHeight,
                                             size / 200, size * 50);
  camera.up.set(0, 0, 1);
  camera.position.set(center.x - 0.62 * size, center.y - 1.05 * size, center.z + 0.62 * size);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(center);
  controls.enableDamping = true;
  controls.dampingFactor = 0.12;
  controls.screenSpacePanning = true;
  controls.update();
  controls.saveState();
  renderer.domElement.addEventListener('dblclick', () => controls.reset());

  // Layer toggles.
  const box = document.getElementById('layers');
  for (const l of layers) {
    const label = document.createElement('label');
    const input = document.createElement('input');
    input.type = 'checkbox';
    input.checked = l.checked;
    input.addEventListener('change', () => { l.group.visible = input.checked; });
    const swatch = document.createElement('span');
    swatch.className = 'swatch';
    swatch.style.background = l.color;
    label.append(input, swatch, document.createTextNode(l.label));
    box.appendChild(label);
  }

  new ResizeObserver(() => {
    const w = container.clientWidth, h = container.clientHeight;
    if (w === 0 || h === 0) return;
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }).observe(container);

  const duration = replay ? replay.t[replay.t.length - 1] - replay.t[0] : 0;
  const start = performance.now();
  function place(now) {
    if (!vehicle) return;
    const cycle = duration + 1.0;
    const t = Math.min(((now - start) / 1000) % cycle, duration) + replay.t[0];
    vehicle.position.copy(positionAt(replay, t));
    clock.textContent = 't = ' + t.toFixed(2) + ' s';
  }
  place(start);
  renderer.render(scene, camera);
  const measured = measureCanvas(renderer);
  body.dataset.sceneColors = String(measured.colors);
  body.dataset.sceneStd = measured.std.toFixed(2);
  body.dataset.scene = 'rendered';
  renderer.setAnimationLoop((now) => {
    controls.update();
    place(now);
    renderer.render(scene, camera);
  });
}

// ---------------------------------------------------------------- plots
const baseLayout = () => ({
  margin: { l: 62, r: 18, t: 12, b: 44 },
  paper_bgcolor: 'rgba(0,0,0,0)',
  plot_bgcolor: '#ffffff',
  font: { family: 'system-ui, -apple-system, Segoe UI, Roboto, Arial, sans-serif', size: 12, color: '#334155' },
  legend: { orientation: 'h', x: 0, y: 1.12 },
  hovermode: 'x unified',
  xaxis: { title: { text: 'time [s]' }, gridcolor: '#eef2f7', zeroline: false },
  yaxis: { gridcolor: '#eef2f7', zeroline: false },
});
const plotConfig = { displaylogo: false, responsive: true };

function emptyPlot(id, text) {
  const div = document.getElementById(id);
  div.classList.add('empty');
  div.style.height = 'auto';
  div.textContent = text;
  return null;
}

function positionPlot() {
  const traces = [];
  const axes = ['x', 'y', 'z'];
  axes.forEach((c, i) => {
    const yaxis = i === 0 ? 'y' : 'y' + (i + 1);
    if (data.planned) {
      traces.push({ x: data.planned.t, y: data.planned[c], xaxis: 'x', yaxis, name: 'planned',
                    legendgroup: 'plan', showlegend: i === 0, mode: 'lines',
                    line: { color: PLOT.plan, dash: 'dash', width: 2 } });
    }
    data.flown.forEach((f, k) => {
      traces.push({ x: f.t, y: f[c], xaxis: 'x', yaxis, name: f.name || 'flown', legendgroup: 'flight' + k,
                    showlegend: i === 0, mode: 'lines',
                    line: { color: PLOT.flight, width: k === 0 ? 2 : 1 }, opacity: k === 0 ? 1 : 0.45 });
    });
  });
  const layout = baseLayout();
  layout.grid = { rows: 3, columns: 1, pattern: 'coupled', roworder: 'top to bottom', ygap: 0.08 };
  layout.yaxis = { title: { text: 'x [m]' }, gridcolor: '#eef2f7', zeroline: false };
  layout.yaxis2 = { title: { text: 'y [m]' }, gridcolor: '#eef2f7', zeroline: false };
  layout.yaxis3 = { title: { text: 'z [m]' }, gridcolor: '#eef2f7', zeroline: false };
  return Plotly.newPlot('plot-position', traces, layout, plotConfig);
}

function errorPlot() {
  const flown = data.flown.filter((f) => f.error && f.error.length);
  if (!flown.length) return emptyPlot('plot-error', 'No simulated flight in this report.');
  const traces = flown.map((f, k) => {
    const mm = f.error.map((e) => 1000 * e);
    const peak = Math.max(...mm);
    return { x: f.t, y: mm, mode: 'lines', name: (f.name || 'flown') + ' (max ' + peak.toFixed(1) + ' mm)',
             line: { color: PLOT.flight, width: k === 0 ? 2 : 1 }, opacity: k === 0 ? 1 : 0.45,
             fill: k === 0 ? 'tozeroy' : 'none', fillcolor: 'rgba(234, 88, 12, 0.10)' };
  });
  const layout = baseLayout();
  layout.yaxis.title = { text: 'error [mm]' };
  layout.yaxis.rangemode = 'tozero';
  return Plotly.newPlot('plot-error', traces, layout, plotConfig);
}

function speedPlot() {
  const traces = [];
  if (data.planned) {
    traces.push({ x: data.planned.t, y: data.planned.speed, mode: 'lines', name: 'planned',
                  line: { color: PLOT.plan, dash: 'dash', width: 2 } });
  }
  data.flown.forEach((f, k) => traces.push({ x: f.t, y: f.speed, mode: 'lines', name: f.name || 'flown',
    line: { color: PLOT.flight, width: k === 0 ? 2 : 1 }, opacity: k === 0 ? 1 : 0.45 }));
  if (!traces.length) return emptyPlot('plot-speed', 'No trajectory in this report.');
  const layout = baseLayout();
  layout.yaxis.title = { text: 'speed [m/s]' };
  layout.yaxis.rangemode = 'tozero';
  return Plotly.newPlot('plot-speed', traces, layout, plotConfig);
}

function rotorPlot() {
  const r = data.rotors;
  if (!r || !r.t.length) return emptyPlot('plot-rotors', 'No rotor commands in this report.');
  const traces = r.values.map((v, i) => ({ x: r.t, y: v, mode: 'lines', name: 'rotor ' + (i + 1),
                                           line: { color: PLOT.rotors[i], width: 1.4 } }));
  if (r.planned) {
    r.planned.forEach((v, i) => traces.push({ x: r.t, y: v, mode: 'lines', name: 'rotor ' + (i + 1) + ' planned',
      showlegend: i === 0, legendgroup: 'planned', line: { color: PLOT.rotors[i], width: 1, dash: 'dot' } }));
  }
  const t0 = r.t[0], t1 = r.t[r.t.length - 1];
  for (const [value, name] of [[r.max, 'upper limit'], [r.min, 'lower limit']]) {
    traces.push({ x: [t0, t1], y: [value, value], mode: 'lines', name, legendgroup: 'limits',
                  line: { color: '#dc2626', dash: 'dash', width: 1.5 }, hoverinfo: 'skip' });
  }
  const layout = baseLayout();
  layout.yaxis.title = { text: r.unit };
  return Plotly.newPlot('plot-rotors', traces, layout, plotConfig);
}

// Issue 14: the plan against its dynamic limits, one stacked panel per quantity.
function limitsPlot() {
  const l = data.limits;
  if (!l || !l.t.length) return emptyPlot('plot-limits', 'No dynamic limits in this trajectory file.');
  const t0 = l.t[0], t1 = l.t[l.t.length - 1];
  const rows = [
    ['speed [m/s]', l.speed, [l.max_speed], l.proven_max_speed],
    ['acceleration [m/s²]', l.acceleration, [l.max_acceleration], l.proven_max_acceleration],
    ['thrust |a + g| [m/s²]', l.thrust, [l.max_thrust, l.min_thrust], l.proven_max_thrust],
    ['tilt [deg]', l.tilt_deg, [l.max_tilt_deg], l.proven_max_tilt_deg],
  ];
  // Jerk and body rate: only when the trajectory was limited in them (the series are null
  // otherwise).
  if (l.jerk) rows.push(['jerk [m/s³]', l.jerk, [l.max_jerk], l.proven_max_jerk]);
  if (l.body_rate) rows.push(['body rate [rad/s]', l.body_rate, [l.max_body_rate], l.proven_max_body_rate]);
  const traces = [];
  const layout = baseLayout();
  layout.grid = { rows: rows.length, columns: 1, pattern: 'independent', roworder: 'top to bottom' };
  layout.showlegend = false;
  rows.forEach(([title, values, limits, proven], i) => {
    const axis = i === 0 ? '' : String(i + 1);
    traces.push({ x: l.t, y: values, mode: 'lines', name: title, xaxis: 'x' + axis, yaxis: 'y' + axis,
                  line: { color: PLOT.plan, width: 1.6 } });
    for (const value of limits) {
      if (value === null || value === undefined) continue;
      traces.push({ x: [t0, t1], y: [value, value], mode: 'lines', name: 'limit', xaxis: 'x' + axis,
                    yaxis: 'y' + axis, line: { color: '#dc2626', dash: 'dash', width: 1.5 }, hoverinfo: 'skip' });
    }
    if (proven !== null && proven !== undefined) {
      traces.push({ x: [t0, t1], y: [proven, proven], mode: 'lines', name: 'proven maximum', xaxis: 'x' + axis,
                    yaxis: 'y' + axis, line: { color: '#16a34a', dash: 'dot', width: 1.2 }, hoverinfo: 'skip' });
    }
    layout['yaxis' + axis] = Object.assign({}, layout.yaxis, { title: { text: title, font: { size: 10 } } });
    // One time axis per panel (the grid is independent), zoomed together; only the bottom
    // panel's carries the title, so that it sits under the last panel, not between the first two.
    layout['xaxis' + axis] = { gridcolor: '#eef2f7', zeroline: false, matches: i === 0 ? undefined : 'x',
                               showticklabels: i === rows.length - 1,
                               title: i === rows.length - 1 ? { text: 'time [s]' } : undefined };
  });
  // The panels drawn, for a reader of the page (and the browser test): their titles in order.
  body.dataset.limitPanels = rows.map((r) => r[0]).join('|');
  // The .tall panel holds four rows; more rows get the same height each.
  if (rows.length > 4) document.getElementById('plot-limits').style.height = Math.round(470 * rows.length / 4) + 'px';
  return Plotly.newPlot('plot-limits', traces, layout, plotConfig);
}

async function buildPlots() {
  const made = [positionPlot, errorPlot, speedPlot, rotorPlot, limitsPlot].map((f) => {
    try { return f(); } catch (error) { fail('plot', error); return null; }
  });
  const drawn = (await Promise.all(made.filter(Boolean))).length;
  body.dataset.plots = 'rendered:' + drawn;
}

try {
  buildScene();
} catch (error) {
  body.dataset.scene = 'failed';
  fail('3-D view', error);
}
buildPlots().catch((error) => { body.dataset.plots = 'failed'; fail('plots', error); })
  .finally(() => { body.dataset.ready = '1'; });
