// armlabd's page: the live feed from /ws (the cell's state ten times a second, and each new
// camera look), the camera's JPEG with overlays drawn here from that data, the arm in 3D
// (arm3d.js), and the buttons, which POST requests as the control socket takes them
// (docs/web.md). window.armlab holds counters a test reads.

const $ = (id) => document.getElementById(id);
const armlab = (window.armlab = { states: 0, views: 0, frames: 0, rendered: 0, last: null, view: null });

// ---------------------------------------------------------------- requests

function headers() {
  const h = { 'Content-Type': 'application/json' };
  const token = $('token').value || sessionStorage.getItem('armlab-token');
  if (token) {
    sessionStorage.setItem('armlab-token', token);
    h.Authorization = 'Bearer ' + token;
  }
  return h;
}

function say(text, bad) {
  const r = $('reply');
  r.textContent = text;
  r.className = 'reply small' + (bad ? ' bad' : '');
}

async function post(path, body) {
  try {
    const res = await fetch(path, { method: 'POST', headers: headers(), body: JSON.stringify(body) });
    const reply = await res.json().catch(() => ({ ok: false, error: 'HTTP ' + res.status }));
    if (res.status === 401) $('token-box').hidden = false;
    return reply;
  } catch (e) {
    return { ok: false, error: 'the daemon did not answer: ' + e.message };
  }
}

async function command(request) {
  const reply = await post('/api/command', request);
  say(request.command + ': ' + (reply.ok ? 'ok' + (reply.note ? ' (' + reply.note + ')' : '')
                                          : reply.error), !reply.ok);
  return reply;
}

document.querySelectorAll('button[data-command]').forEach((b) => {
  b.addEventListener('click', () => command(JSON.parse(b.dataset.command)));
});
$('estop').addEventListener('click', async () => {
  const reply = await post('/api/estop', {});
  say('e-stop: ' + (reply.ok ? 'sent to the controller' : reply.error), !reply.ok);
});
$('teach-save').addEventListener('click', () =>
  command({ command: 'teach_save', file: $('teach-name').value || 'taught' }));

// ---------------------------------------------------------------- tasks

async function loadTasks() {
  const reply = await post('/api/command', { command: 'task_list' });
  const select = $('task-select');
  select.replaceChildren();
  for (const name of reply.shipped || []) select.add(new Option(name, name));
}
let uploaded = null; // the path of the last checked upload, started instead of a shipped task

$('task-start').addEventListener('click', () =>
  command({ command: 'task_run', task: uploaded || $('task-select').value }));
$('task-select').addEventListener('change', () => { uploaded = null; });
$('task-cancel').addEventListener('click', () => command({ command: 'task_cancel' }));
$('task-file').addEventListener('change', async (e) => {
  const f = e.target.files[0];
  if (!f) return;
  $('task-yaml').value = await f.text();
  $('task-name').value = f.name.replace(/\.ya?ml$/, '').replace(/[^A-Za-z0-9_-]/g, '_');
});
$('task-check').addEventListener('click', async () => {
  const name = $('task-name').value || 'uploaded';
  const reply = await post('/api/task', { name, yaml: $('task-yaml').value });
  const list = $('task-errors');
  list.replaceChildren();
  for (const e of reply.errors || []) {
    const li = document.createElement('li');
    li.textContent = `line ${e.line}, column ${e.column}: ${e.message}`;
    list.append(li);
  }
  if (reply.ok) {
    uploaded = reply.file;
    say('task checked: ' + reply.file + ' (start runs it)');
  } else {
    uploaded = null;
    say(reply.error || `the task has ${(reply.errors || []).length} error(s): nothing started`, true);
  }
});

function showTask(t) {
  if (!t) return;
  const state = t.state || 'idle';
  $('task-state').textContent = (t.task ? t.task + ': ' : '') + state;
  $('task-state').className = 'pill ' + state;
  $('task-step').textContent = t.step ? `${t.step} (${t.steps_begun}/${t.steps_planned} steps, ` +
      `${t.retries} retries, ${t.elapsed_s.toFixed(1)} s)` : '';
  const score = t.result && t.result.score;
  $('task-score').textContent = score ? `score ${score.points} of ${score.max_points}` +
      (score.success ? ' (event met)' : '') : (t.result ? t.result.outcome || '' : '');
  const lines = $('task-lines');
  lines.replaceChildren();
  for (const l of t.lines || []) {
    const li = document.createElement('li');
    li.textContent = `${l.at_s.toFixed(1)} s  ${l.what}`;
    lines.append(li);
  }
  lines.scrollTop = lines.scrollHeight;
}

// ---------------------------------------------------------------- joints, safety

const history = []; // {t, measured[5], commanded[5]} over the last 10 s
const kPlotSeconds = 10;
const kJointColours = ['#ff7043', '#66bb6a', '#42a5f5', '#ffca28', '#ab47bc'];

function showJoints(joints) {
  const body = $('joints').tBodies[0];
  if (body.rows.length !== joints.length) {
    body.replaceChildren();
    joints.forEach(() => body.insertRow().innerHTML = '<td></td>'.repeat(7));
  }
  joints.forEach((j, i) => {
    const c = body.rows[i].cells;
    const follow = Math.abs(j.following_error_deg);
    c[0].innerHTML = `<span style="color:${kJointColours[i]}">&#9632;</span> ${j.name}`;
    c[1].textContent = j.measured_deg.toFixed(1);
    c[2].textContent = j.commanded_deg.toFixed(1);
    c[3].textContent = `${j.min_deg.toFixed(0)} .. ${j.max_deg.toFixed(0)}`;
    const v = Math.abs(j.velocity_deg_s) / j.velocity_limit_deg_s;
    c[4].innerHTML = `${j.velocity_deg_s.toFixed(0)} <span class="bar" style="width:${Math.min(40, 40 * v)}px"></span>`;
    c[5].textContent = `${j.following_error_deg.toFixed(2)} / ${j.following_limit_deg.toFixed(1)}`;
    c[5].className = follow > 0.5 * j.following_limit_deg ? 'warn' : '';
    c[6].textContent = j.effort_nm.toFixed(2) + ' N m' + (j.stale ? ' (stale)' : '');
  });
}

function plot() {
  const canvas = $('plot');
  const w = (canvas.width = canvas.clientWidth || 560);
  const h = canvas.height;
  const g = canvas.getContext('2d');
  g.clearRect(0, 0, w, h);
  if (history.length < 2) return;
  const t1 = history[history.length - 1].t;
  let lo = Infinity, hi = -Infinity;
  for (const s of history) for (const v of s.measured.concat(s.commanded)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  const pad = Math.max(5, 0.1 * (hi - lo));
  lo -= pad; hi += pad;
  const x = (t) => w * (1 - (t1 - t) / kPlotSeconds);
  const y = (v) => h - (h * (v - lo)) / (hi - lo);
  g.strokeStyle = '#30363d';
  g.beginPath(); g.moveTo(0, y(0)); g.lineTo(w, y(0)); g.stroke();
  for (let j = 0; j < 5; ++j) {
    for (const [key, dash] of [['commanded', [4, 4]], ['measured', []]]) {
      g.setLineDash(dash);
      g.strokeStyle = kJointColours[j];
      g.beginPath();
      history.forEach((s, k) => (k ? g.lineTo : g.moveTo).call(g, x(s.t), y(s[key][j])));
      g.stroke();
    }
  }
  g.setLineDash([]);
}

function showSafety(m) {
  const safety = m.status.safety;
  const pill = $('safety');
  pill.textContent = safety + (m.status.torque ? '' : ' (torque off)');
  pill.className = 'pill ' + safety.replace('-', '');
  $('cell').textContent = m.status.cell || '';
  const loop = m.loop;
  $('loop').textContent = loop
    ? `loop ${loop.achieved_rate_hz.toFixed(1)} of ${loop.target_rate_hz} Hz; wake-up late p50 ` +
      `${loop.wake_late_us.p50} us, p99 ${loop.wake_late_us.p99} us, max ${loop.wake_late_us.max} us; ` +
      `cycle p99 ${loop.cycle_us.p99} us; overruns ${loop.overruns}`
    : 'loop: lockstep (no timing)';
  const b = m.bus || {};
  const missed = b.missed_by_servo || {};
  $('bus').textContent = `bus: ${b.reads} reads, ${b.writes} writes, ${b.timeouts} timeouts, ` +
    `${b.partial_reads} partial, ${b.write_errors} write errors; missed by servo: ` +
    Object.entries(missed).map(([k, v]) => `${k} ${v}`).join(', ') +
    `; e-stops ${m.status.estops_taken} (from pages ${m.web_estops})`;
  const list = $('transitions');
  list.replaceChildren();
  for (const t of [...m.transitions].reverse()) {
    const li = document.createElement('li');
    li.className = t.to.replace('-', '');
    li.textContent = `${t.at_s.toFixed(2)} s: ${t.why}`;
    list.append(li);
  }
}

function onState(m) {
  armlab.states += 1;
  armlab.last = m;
  showSafety(m);
  showJoints(m.joints);
  history.push({ t: m.time_s, measured: m.joints.map((j) => j.measured_deg),
                 commanded: m.joints.map((j) => j.commanded_deg) });
  while (history.length && history[0].t < m.time_s - kPlotSeconds) history.shift();
  plot();
  showTask(m.task);
  if (arm3d) arm3d.arm(m.chain_mm);
}

// ---------------------------------------------------------------- camera

const kBlockColours = { red: '#ff1744', orange: '#ff9100', yellow: '#ffea00', green: '#00e676',
  blue: '#2979ff', violet: '#d500f9', purple: '#d500f9', pink: '#ff80ab', unknown: '#ffffff' };
let loading = false;
let wantedSequence = -1;

function fetchFrame() {
  if (loading || !armlab.view || armlab.view.sequence === wantedSequence) return;
  // One frame at a time: a slow link gets fewer frames, never a queue of old ones.
  loading = true;
  wantedSequence = armlab.view.sequence;
  const img = $('camera');
  img.onload = () => {
    // Read the size here: while the next frame loads, Chromium reports naturalWidth 0.
    armlab.frameSize = [img.naturalWidth, img.naturalHeight];
    loading = false; armlab.frames += 1; drawOverlay(); fetchFrame();
  };
  img.onerror = () => { loading = false; setTimeout(fetchFrame, 500); };
  img.src = `/api/camera.jpg?seq=${wantedSequence}${$('show-depth').checked ? '&depth=1' : ''}`;
}

function polyline(g, pts, close) {
  if (!pts || pts.length < 2) return;
  g.beginPath();
  pts.forEach(([u, v], i) => (i ? g.lineTo(u, v) : g.moveTo(u, v)));
  if (close) g.closePath();
  g.stroke();
}

function drawOverlay() {
  const v = armlab.view;
  const canvas = $('overlay');
  if (!v) return;
  canvas.width = v.width;
  canvas.height = v.height;
  const g = canvas.getContext('2d');
  g.lineWidth = 1;
  if ($('show-grid').checked) {
    g.strokeStyle = 'rgba(255,255,255,0.25)';
    for (const line of v.grid) polyline(g, line, false);
  }
  if ($('show-mask').checked) {
    g.fillStyle = 'rgba(0,200,255,0.18)';
    g.strokeStyle = 'rgba(0,200,255,0.8)';
    for (const poly of v.arm_mask) {
      if (poly.length < 3) continue;
      g.beginPath();
      poly.forEach(([u, w], i) => (i ? g.lineTo(u, w) : g.moveTo(u, w)));
      g.closePath(); g.fill(); g.stroke();
    }
  }
  if ($('show-tags').checked) {
    for (const t of v.tags) {
      g.strokeStyle = '#00e676'; g.lineWidth = 2;
      polyline(g, t.corners_px, true);
      if (t.reprojected_px) { g.strokeStyle = '#ff00ff'; g.lineWidth = 1; g.setLineDash([3, 3]); polyline(g, t.reprojected_px, true); g.setLineDash([]); }
      g.fillStyle = '#00e676'; g.font = '12px sans-serif';
      g.fillText(String(t.id), t.corners_px[0][0], t.corners_px[0][1] + 14);
    }
  }
  if ($('show-blocks').checked) {
    for (const b of v.blocks) {
      const o = b.outline_px;
      if (!o || o.length < 8) continue;
      g.strokeStyle = kBlockColours[b.colour] || '#fff';
      g.lineWidth = 2; polyline(g, o.slice(0, 4), true);
      g.lineWidth = 1; polyline(g, o.slice(4, 8), true);
      for (let i = 0; i < 4; ++i) polyline(g, [o[i], o[i + 4]], false);
      g.fillStyle = '#fff'; g.font = '11px sans-serif';
      const size = b.side_m > 0.03 ? 'L' : 'S';
      g.fillText(`#${b.id} ${b.colour} ${size} ${(100 * b.confidence).toFixed(0)}%`, o[0][0], o[0][1] - 4);
    }
  }
  $('camera-info').textContent = `frame ${v.sequence}, ${v.blocks.length} blocks` +
    (v.calibration ? `, calibrated from ${v.calibration.tags_used} tags ` +
      `(${v.calibration.reprojection_rms_px.toFixed(2)} px)` : ', not calibrated yet');
  $('blocks-list').textContent = v.blocks.map((b) =>
    `#${b.id} ${b.colour} ${(b.side_m * 1e3).toFixed(0)} mm at (${b.top_centre_m.map((c) => (c * 1e3).toFixed(0)).join(', ')})` +
    (b.level > 1 ? ` level ${b.level}` : '') + (b.hidden ? ' (hidden)' : '')).join('; ');
}

function onView(v) {
  armlab.views += 1;
  armlab.view = v;
  fetchFrame();
  if (arm3d) arm3d.scene(v);
}

['show-tags', 'show-blocks', 'show-mask', 'show-grid'].forEach((id) => $(id).addEventListener('change', drawOverlay));
$('show-depth').addEventListener('change', () => { wantedSequence = -1; fetchFrame(); });

// A click on the image: its ray met with the board (z = 0), then the tool 80 mm above there.
$('overlay').addEventListener('click', (e) => {
  const v = armlab.view;
  if (!v || !v.camera) { say('click-to-move needs the camera calibrated first', true); return; }
  const r = e.target.getBoundingClientRect();
  const u = ((e.clientX - r.left) / r.width) * v.width;
  const w = ((e.clientY - r.top) / r.height) * v.height;
  const c = v.camera;
  const ray = [(u - c.cx) / c.fx, (w - c.cy) / c.fy, 1];
  const M = c.world_from_camera_mm;
  const dir = [0, 1, 2].map((i) => M[i][0] * ray[0] + M[i][1] * ray[1] + M[i][2] * ray[2]);
  const origin = [M[0][3], M[1][3], M[2][3]];
  if (dir[2] >= 0) { say('that pixel does not look at the board', true); return; }
  const s = -origin[2] / dir[2];
  const p = [origin[0] + s * dir[0], origin[1] + s * dir[1], 80];
  command({ command: 'move_to', point_mm: p.map((x) => Math.round(x)) });
});

// ---------------------------------------------------------------- the live feed

function connect() {
  const ws = new WebSocket(`ws://${location.host}/ws`);
  ws.onopen = () => { $('link').textContent = 'live'; };
  ws.onmessage = (e) => {
    const m = JSON.parse(e.data);
    if (m.type === 'state') onState(m);
    else if (m.type === 'view') onView(m);
  };
  ws.onclose = () => {
    $('link').textContent = 'reconnecting...';
    $('safety').textContent = 'no link';
    $('safety').className = 'pill';
    setTimeout(connect, 1000);
  };
}

let arm3d = null;
import('./arm3d.js')
  .then((m) => m.start($('arm3d'), () => { armlab.rendered += 1; }))
  .then((view) => { arm3d = view; if (armlab.view) arm3d.scene(armlab.view); })
  .catch((e) => {
    $('arm3d').textContent = 'The 3D view needs three.js in the build tree (scripts/setup installs it): ' + e.message;
  });
if (!['127.0.0.1', 'localhost', '[::1]'].includes(location.hostname)) $('token-box').hidden = false;
loadTasks();
connect();
