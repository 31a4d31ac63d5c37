// exrdeepview's page: every URL is relative to the token path the page was served from.
'use strict';
const $ = (id) => document.getElementById(id);
const state = { files: [], pin: null, sub: null, a: 0, b: 1, dumps: {} };
window.inspector = state; // read by the browser test

function fmt(v) {
  if (v === null || v === undefined) return 'inf';
  if (typeof v !== 'number') return String(v);
  return Number.isInteger(v) ? String(v) : String(Number(v.toPrecision(9)));
}

async function getJson(url) {
  const r = await fetch(url);
  const j = await r.json();
  if (!r.ok) throw new Error(j.error || r.statusText);
  return j;
}

function params(extra) {
  const p = new URLSearchParams(extra || {});
  p.set('filter', $('filter').value);
  if ($('legacy').checked) p.set('legacy', '1');
  if ($('slice').checked) {
    if ($('near').value !== '') p.set('near', $('near').value);
    if ($('far').value !== '') p.set('far', $('far').value);
  }
  return p;
}

function showError(msg) {
  const d = document.createElement('div');
  d.textContent = msg;
  $('errors').appendChild(d);
}

async function loadImage(img, url, caption, label) {
  const r = await fetch(url);
  if (!r.ok) {
    const j = await r.json().catch(() => ({}));
    img.removeAttribute('src');
    caption.textContent = label + ': error: ' + (j.error || r.status);
    return;
  }
  const blob = await r.blob();
  const old = img.src;
  await new Promise((done) => { img.onload = done; img.src = URL.createObjectURL(blob); });
  if (old.startsWith('blob:')) URL.revokeObjectURL(old);
  const max = r.headers.get('X-Map-Max');
  const scaled = img.id === 'image-diff' || $('view').value !== 'flat';
  caption.textContent = label + (scaled && max ? ' (top of scale: ' + fmt(Number(max)) + ')' : '');
  const f = state.files[Number(img.dataset.file)];
  if (f && f.data_window) {
    const w = f.data_window.max[0] - f.data_window.min[0] + 1;
    const h = f.data_window.max[1] - f.data_window.min[1] + 1;
    const zoom = Math.max(0.25, Math.min(8, Math.floor(Math.min(640 / w, 520 / h) * 4) / 4 || 0.25));
    img.style.width = Math.round(w * zoom) + 'px';
    img.style.height = Math.round(h * zoom) + 'px';
  }
}

function refreshImages() {
  const view = $('view').value;
  const compare = $('compare').checked && state.files.length > 1;
  $('image-a').dataset.file = state.a;
  $('image-b').dataset.file = state.b;
  $('image-diff').dataset.file = state.a;
  const p = params({ view: view, exposure: $('exposure').value });
  const nameA = state.files[state.a] ? state.files[state.a].name : '';
  const jobs = [loadImage($('image-a'), 'api/file/' + state.a + '/image.png?' + p, $('caption-a'), 'A ' + nameA)];
  $('figure-b').hidden = !compare;
  $('figure-diff').hidden = !compare;
  if (compare) {
    jobs.push(loadImage($('image-b'), 'api/file/' + state.b + '/image.png?' + p, $('caption-b'), 'B ' + state.files[state.b].name));
    jobs.push(loadImage($('image-diff'), 'api/diff.png?' + params({ a: state.a, b: state.b }), $('caption-diff'), '|A - B|'));
  }
  return Promise.all(jobs);
}

function pixelAt(img, ev) {
  const f = state.files[Number(img.dataset.file)];
  if (!f || !f.data_window || !img.naturalWidth) return null;
  const rect = img.getBoundingClientRect();
  const x = Math.floor((ev.clientX - rect.left) / rect.width * img.naturalWidth) + f.data_window.min[0];
  const y = Math.floor((ev.clientY - rect.top) / rect.height * img.naturalHeight) + f.data_window.min[1];
  return [x, y];
}

let hoverTimer = null;
function hover(img, ev) {
  const xy = pixelAt(img, ev);
  if (!xy) return;
  clearTimeout(hoverTimer);
  hoverTimer = setTimeout(async () => {
    try {
      const d = await getJson('api/file/' + img.dataset.file + '/pixel?' + params({ x: xy[0], y: xy[1] }));
      const vals = Object.entries($('legacy').checked ? d.flattened_legacy : d.flattened).map(([k, v]) => k + ' ' + fmt(v)).join('  ');
      $('hover').textContent = '(' + xy[0] + ', ' + xy[1] + ')  ' + d.sample_count + ' samples  ' + vals;
    } catch (e) { $('hover').textContent = '(' + xy[0] + ', ' + xy[1] + ')  ' + e.message; }
  }, 40);
}

function maskGrid(rows) {
  const g = document.createElement('div');
  g.className = 'mask';
  for (const row of rows) for (const c of row) {
    const s = document.createElement('span');
    if (c === '#') s.className = 'on';
    g.appendChild(s);
  }
  return g;
}

function sampleRows(s) {
  const cells = [['#', s.file_index], ['Z', s.Z], ['ZBack', s.ZBack]];
  for (const [k, v] of Object.entries(s.channels)) cells.push([k, v]);
  for (const [k, v] of Object.entries(s.id)) cells.push([k, v]);
  cells.push(['flags', s.flag_names], ['mask', s.mask], ['coverage', s.coverage]);
  return cells;
}

function fillTable(table, dump, other) {
  const head = table.querySelector('thead'), body = table.querySelector('tbody');
  head.innerHTML = ''; body.innerHTML = '';
  if (!dump.samples.length) { body.innerHTML = '<tr><td>no samples</td></tr>'; return; }
  const hr = document.createElement('tr');
  for (const [k] of sampleRows(dump.samples[0])) {
    const th = document.createElement('th'); th.textContent = k; hr.appendChild(th);
  }
  hr.appendChild(document.createElement('th')).textContent = 'grid';
  head.appendChild(hr);
  dump.samples.forEach((s, i) => {
    const tr = document.createElement('tr');
    tr.dataset.fileIndex = s.file_index;
    const o = other && other.samples[i] ? sampleRows(other.samples[i]) : null;
    sampleRows(s).forEach(([k, v], j) => {
      const td = document.createElement('td');
      td.textContent = fmt(v);
      td.dataset.key = k;
      if (other && (!o || o[j][0] !== k || fmt(o[j][1]) !== fmt(v))) td.className = 'differs';
      tr.appendChild(td);
    });
    const td = document.createElement('td'); td.appendChild(maskGrid(s.mask_rows)); tr.appendChild(td);
    if (state.sub && state.sub.samples.includes(s.file_index) && table.id === 'samples-a') tr.className = 'covering';
    body.appendChild(tr);
  });
}

function flatText(el, label, dump) {
  const line = (d) => Object.entries(d).map(([k, v]) => k + ' ' + fmt(v)).join('  ');
  el.innerHTML = '';
  // "shown": the value the image shows with the current settings (legacy or not).
  const shown = $('legacy').checked ? dump.flattened_legacy : dump.flattened;
  for (const [name, d] of [['shown', shown], ['flattened', dump.flattened], ['legacy', dump.flattened_legacy]]) {
    const div = document.createElement('div');
    div.textContent = label + ' ' + name + ': ' + line(d);
    div.dataset.kind = name;
    for (const [k, v] of Object.entries(d)) div.dataset['ch' + k] = v === null ? 'inf' : v;
    el.appendChild(div);
  }
}

async function pin(xy) {
  state.pin = xy;
  // Answers can come back out of order (a slice toggled while a query is on its way): only the
  // newest query may fill the panel.
  const generation = state.pinGeneration = (state.pinGeneration || 0) + 1;
  const compare = $('compare').checked && state.files.length > 1;
  const q = params({ x: xy[0], y: xy[1] });
  try {
    const a = await getJson('api/file/' + state.a + '/pixel?' + q);
    const b = compare ? await getJson('api/file/' + state.b + '/pixel?' + q).catch((e) => ({ error: e.message })) : null;
    if (generation !== state.pinGeneration) return;
    state.dumps = { a: a, b: b };
    $('pixel-title').textContent = 'pixel (' + xy[0] + ', ' + xy[1] + '): ' + a.sample_count + ' samples' +
      (b && !b.error ? ', B ' + b.sample_count : '');
    flatText($('flat-a'), 'A', a);
    fillTable($('samples-a'), a, b && !b.error ? b : null);
    $('samples-b').hidden = !b;
    $('flat-b').innerHTML = '';
    if (b && b.error) $('flat-b').textContent = 'B: ' + b.error;
    else if (b) { flatText($('flat-b'), 'B', b); fillTable($('samples-b'), b, a); }
    if (state.sub) await pickSubpixel(state.sub.sx, state.sub.sy);
    document.body.dataset.pinned = xy.join(',');
  } catch (e) {
    if (generation === state.pinGeneration) $('pixel-title').textContent = 'pixel (' + xy + '): ' + e.message;
  }
}

function buildSubpixelGrid() {
  const g = $('subpixel-grid');
  for (let row = 0; row < 8; ++row) for (let sx = 0; sx < 8; ++sx) {
    const sy = 7 - row; // top row first, as the image shows it
    const b = document.createElement('button');
    b.title = 'subpixel (' + sx + ', ' + sy + ')';
    b.id = 'sub-' + sx + '-' + sy;
    b.onclick = () => pickSubpixel(sx, sy);
    g.appendChild(b);
  }
}

async function pickSubpixel(sx, sy) {
  if (!state.pin) return;
  document.querySelectorAll('#subpixel-grid button').forEach((b) => b.classList.remove('picked'));
  $('sub-' + sx + '-' + sy).classList.add('picked');
  const d = await getJson('api/file/' + state.a + '/subpixel?' + params({ x: state.pin[0], y: state.pin[1], sx: sx, sy: sy }));
  state.sub = d;
  document.querySelectorAll('#samples-a tbody tr').forEach((tr) => {
    tr.className = d.samples.includes(Number(tr.dataset.fileIndex)) ? 'covering' : '';
  });
  $('subpixel-info').textContent = 'subpixel (' + sx + ', ' + sy + '): samples ' + (d.samples.join(', ') || 'none') +
    '; flattened ' + Object.entries(d.flattened).map(([k, v]) => k + ' ' + fmt(v)).join('  ');
  plot(d.curve);
}

function plot(c) {
  const svg = $('curve');
  svg.innerHTML = '';
  const W = 460, H = 200, L = 40, B = 20;
  if (!c.z.length) return;
  const z0 = c.z[0], z1 = c.z[c.z.length - 1] > z0 ? c.z[c.z.length - 1] : z0 + 1;
  const X = (z) => L + (z - z0) / (z1 - z0) * (W - L - 10), Y = (v) => 10 + (1 - v) * (H - B - 10);
  const ns = 'http://www.w3.org/2000/svg';
  const add = (tag, attrs, text) => {
    const e = document.createElementNS(ns, tag);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
    if (text) e.textContent = text;
    svg.appendChild(e);
  };
  add('line', { x1: L, y1: Y(0), x2: W - 10, y2: Y(0), stroke: '#666' });
  add('line', { x1: L, y1: Y(0), x2: L, y2: Y(1), stroke: '#666' });
  add('text', { x: 2, y: Y(1) + 4, fill: '#aaa', 'font-size': 10 }, '1');
  add('text', { x: 2, y: Y(0), fill: '#aaa', 'font-size': 10 }, '0');
  add('text', { x: L, y: H - 4, fill: '#aaa', 'font-size': 10 }, 'Z ' + fmt(z0));
  add('text', { x: W - 90, y: H - 4, fill: '#aaa', 'font-size': 10 }, fmt(z1));
  const path = (vals) => vals.map((v, i) => (i ? 'L' : 'M') + X(c.z[i]).toFixed(1) + ' ' + Y(v).toFixed(1)).join(' ');
  add('path', { d: path(c.alpha), stroke: '#f0a030', fill: 'none', 'stroke-width': 2 });
  add('path', { d: path(c.transmittance), stroke: '#40a0f0', fill: 'none', 'stroke-width': 2 });
  add('text', { x: W - 150, y: 22, fill: '#f0a030', 'font-size': 11 }, 'alpha in front of z');
  add('text', { x: W - 150, y: 36, fill: '#40a0f0', 'font-size': 11 }, 'transmittance T(z)');
}

async function show3d() {
  if (!state.pin || typeof THREE === 'undefined') { $('view3d').textContent = 'no three.js or no pixel'; return; }
  // The pin may change or clear while the points are on their way: keep the one asked about.
  const at = state.pin.slice();
  const d = await getJson('api/file/' + state.a + '/points?' + params({ x: at[0], y: at[1], radius: 24 }));
  const el = $('view3d'); el.innerHTML = '';
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setSize(540, 360); el.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  const geo = new THREE.BufferGeometry();
  const pos = [], col = [];
  let zmin = Infinity, zmax = -Infinity;
  for (const p of d.points) if (isFinite(p[2])) { zmin = Math.min(zmin, p[2]); zmax = Math.max(zmax, p[2]); }
  const zs = zmax > zmin ? 48 / (zmax - zmin) : 1;
  for (const p of d.points) {
    if (!isFinite(p[2])) continue;
    pos.push(p[0] - at[0], at[1] - p[1], -(p[2] - zmin) * zs);
    const a = p[7] > 0 ? p[7] : 1;
    col.push(Math.min(1, p[4] / a), Math.min(1, p[5] / a), Math.min(1, p[6] / a));
  }
  geo.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
  geo.setAttribute('color', new THREE.Float32BufferAttribute(col, 3));
  scene.add(new THREE.Points(geo, new THREE.PointsMaterial({ size: 0.8, vertexColors: true })));
  const camera = new THREE.PerspectiveCamera(50, 1.5, 0.1, 1000);
  let angle = 0.6;
  const draw = () => {
    camera.position.set(90 * Math.sin(angle), 30, 90 * Math.cos(angle) - 24);
    camera.lookAt(0, 0, -24);
    renderer.render(scene, camera);
  };
  draw();
  renderer.domElement.onmousemove = (ev) => { if (ev.buttons) { angle += ev.movementX * 0.01; draw(); } };
}

async function start() {
  buildSubpixelGrid();
  state.files = await getJson('api/files');
  for (const f of state.files) {
    for (const sel of [$('file-a'), $('file-b')]) {
      const o = document.createElement('option');
      o.value = f.index; o.textContent = f.index + ': ' + f.name + (f.error ? ' (error)' : '');
      sel.appendChild(o);
    }
    if (f.error) showError(f.name + ': ' + f.error);
  }
  state.a = state.files.findIndex((f) => !f.error);
  if (state.a < 0) state.a = 0;
  state.b = state.files.length > 1 ? (state.a + 1) % state.files.length : state.a;
  $('file-a').value = state.a; $('file-b').value = state.b;
  const f = state.files[state.a];
  if (f && f.depth_range) { $('near').value = f.depth_range[0]; $('far').value = f.depth_range[1]; }
  const inside = (f, xy) => f && f.data_window && xy[0] >= f.data_window.min[0] && xy[0] <= f.data_window.max[0] &&
    xy[1] >= f.data_window.min[1] && xy[1] <= f.data_window.max[1];
  const redo = () => {
    refreshImages();
    if (state.pin && !inside(state.files[state.a], state.pin)) state.pin = null;
    if (state.pin) pin(state.pin);
  };
  for (const id of ['view', 'filter', 'legacy', 'slice', 'near', 'far', 'compare']) $(id).onchange = redo;
  $('exposure').oninput = () => { $('exposure-value').textContent = $('exposure').value; refreshImages(); };
  $('file-a').onchange = () => { state.a = Number($('file-a').value); redo(); };
  $('file-b').onchange = () => { state.b = Number($('file-b').value); redo(); };
  for (const img of [$('image-a'), $('image-b'), $('image-diff')]) {
    img.onmousemove = (ev) => hover(img, ev);
    img.onclick = (ev) => { const xy = pixelAt(img, ev); if (xy) pin(xy); };
  }
  $('show-3d').onclick = show3d;
  await refreshImages();
  document.body.dataset.ready = '1';
}

start().catch((e) => showError(e.message));
