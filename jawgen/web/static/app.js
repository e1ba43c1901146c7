// jawgen serve: the page. Plain JS, no library; every request goes to this server.
"use strict";
const $ = (s) => document.querySelector(s);
const $$ = (s) => Array.from(document.querySelectorAll(s));
const S = {   // the page's state: the part table, the uploaded mesh and its poses, the job, the drawing
  table: null, mesh: null, poses: null, rest: null, target: null, job: null, drawn: [], com: [4, 2],
};
const GRIPPER = ["tip_radius", "clearance", "tool_radius", "drive"];

async function api(method, url, body, type) {
  const opt = { method, headers: {} };
  if (body !== undefined) {
    opt.body = type ? body : JSON.stringify(body);
    opt.headers["Content-Type"] = type || "application/json";
  }
  const r = await fetch(url, opt);
  let doc = {};
  try { doc = await r.json(); } catch (e) { doc = { error: `HTTP ${r.status}` }; }
  if (!r.ok) { const err = new Error(doc.error || `HTTP ${r.status}`); err.field = doc.field; throw err; }
  return doc;
}

function clearErrors() { $$(".err").forEach((e) => { e.textContent = ""; }); }
function showError(err) {
  const el = $(`.err[data-field="${err.field}"]`) || $('.err[data-field="file"]');
  el.textContent = err.message;
}

// ------------------------------------------------------------------ the part: shipped, file, mesh, drawn
function setTable(table, note) {
  S.table = table;
  const isMesh = !!S.mesh;
  $("#f-units").value = table.units || "mm";
  $("#f-com").value = Array.isArray(table.com) && !isMesh ? table.com.join(", ") : "";
  $("#f-com").disabled = isMesh;
  for (const k of ["mu_table", "mu_tip", "epsilon", "target_angle"]) {
    const v = table[k];
    $(`#f-${k}`).value = v === undefined ? "" : Array.isArray(v) ? v.join("-") : String(v);
  }
  const g = table.gripper || {};
  for (const k of GRIPPER) $(`[id="f-gripper.${k}"]`).value = g[k] === undefined ? "" : String(g[k]);
  $("#part-name").textContent = note || `part: ${table.name || "part"}`;
  $("#run").disabled = false;
}

function number(text) {
  const t = text.trim();
  return t !== "" && isFinite(Number(t)) ? Number(t) : t;
}
function friction(text) {   // "0.2", "0.15-0.25", "0.15, 0.25", "[0.15, 0.25]"
  const t = text.trim().replace(/^\[|\]$/g, "");
  const m = t.match(/^([0-9.eE+]+)\s*(?:-|,|–)\s*([0-9.eE+]+)$/);
  return m ? [Number(m[1]), Number(m[2])] : number(t);
}

function buildTable() {
  const t = JSON.parse(JSON.stringify(S.table || {}));
  t.units = $("#f-units").value;
  if (!S.mesh) {
    const c = $("#f-com").value.trim();
    const parts = c.replace(/^\[|\]$/g, "").split(/[,\s]+/).filter((x) => x !== "");
    t.com = parts.length === 2 && parts.every((x) => isFinite(Number(x))) ? parts.map(Number) : c;
  }
  for (const k of ["mu_table", "mu_tip", "epsilon", "target_angle"]) {
    const v = $(`#f-${k}`).value;
    if (v.trim() === "") delete t[k];
    else t[k] = k.startsWith("mu") ? friction(v) : number(v);
  }
  if (S.mesh) {   // as `jawgen design MESH --from-pose I --to-pose J [--target-angle A]` builds the table
    for (const k of ["target_pose", "toppling_edge", "target_edge"]) delete t[k];
    t.initial_pose = S.rest;
    const rest = S.poses.find((p) => p.index === S.rest);
    if (t.target_angle === undefined) t.target_pose = S.target;
    else t.toppling_edge = rest ? rest.neighbours.indexOf(S.target) : -1;
  }
  const g = Object.assign({}, t.gripper || {});
  for (const k of GRIPPER) {
    const v = $(`[id="f-gripper.${k}"]`).value;
    if (v.trim() === "") delete g[k]; else g[k] = k === "drive" ? v : number(v);
  }
  if (Object.keys(g).length) t.gripper = g; else delete t.gripper;
  return t;
}

async function loadShipped() {
  clearErrors(); S.mesh = null;
  const name = $("#shipped").value;
  try {
    setTable((await api("GET", `/api/parts/${encodeURIComponent(name)}`)).table);
  } catch (e) { showError(e); }
}

async function uploadPartFile(file) {
  clearErrors(); S.mesh = null;
  try {
    const url = `/api/partfile?filename=${encodeURIComponent(file.name)}`;
    const doc = await api("POST", url, file, "application/toml");
    setTable(doc.table);
  } catch (e) { showError(e); }
}

async function uploadMesh(file) {
  clearErrors();
  $("#poses").textContent = "finding the stable poses…";
  try {
    const units = $("#f-units").value;
    const doc = await api("POST", `/api/mesh?filename=${encodeURIComponent(file.name)}&units=${units}`, file,
      "application/octet-stream");
    S.mesh = doc.mesh; S.poses = doc.poses; S.rest = null; S.target = null;
    S.table = { name: doc.name, units, density: 1.0 };
    drawPoses();
  } catch (e) { $("#poses").textContent = ""; S.mesh = null; showError(e); }
}

function drawPoses() {
  const box = $("#poses");
  box.textContent = "";
  const help = document.createElement("p");
  help.className = "hint";
  help.textContent = S.rest === null ? "Pick the resting pose." :
    S.target === null ? `Resting on pose ${S.rest}: pick the target (a neighbour, outlined).` :
      `Pose ${S.rest} → pose ${S.target}. Set the frictions and design.`;
  box.appendChild(help);
  const rest = S.poses.find((p) => p.index === S.rest);
  for (const p of S.poses) {
    const d = document.createElement("div");
    d.className = "pose" + (p.index === S.rest ? " rest" : "") + (p.index === S.target ? " target" : "");
    d.dataset.pose = p.index;
    const selectable = S.rest === null || p.index === S.rest || (rest && rest.targets.includes(p.index));
    d.style.opacity = selectable ? 1 : 0.45;
    d.innerHTML = `<img src="/api/mesh/${S.mesh}/${p.picture}" alt="pose ${p.index}"><br>pose ${p.index}, ` +
      `p = ${p.probability.toFixed(3)}`;
    d.onclick = () => {
      if (S.rest === null || p.index === S.rest) {
        S.rest = S.rest === p.index ? null : p.index;
        S.target = null;
      }
      else if (rest.targets.includes(p.index)) S.target = p.index;
      drawPoses();
      if (S.rest !== null && S.target !== null) {
        setTable(S.table, `mesh ${S.table.name}: pose ${S.rest} → ${S.target}`);
      }
    };
    box.appendChild(d);
  }
  box.prepend(help);
}

// drawn outline: a grid of 14 x 10 units, 30 px each, z up
const PX = 30, H = 300;
function drawGrid() {
  const svg = $("#grid");
  let s = "";
  for (let x = 0; x <= 14; x++) s += `<line x1="${x * PX}" y1="0" x2="${x * PX}" y2="${H}" stroke="#eee"/>`;
  for (let z = 0; z <= 10; z++) {
    s += `<line x1="0" y1="${H - z * PX}" x2="420" y2="${H - z * PX}" stroke="#eee"/>`;
  }
  s += `<line x1="0" y1="${H - 1}" x2="420" y2="${H - 1}" stroke="#888" stroke-width="2"/>`;
  if (S.drawn.length) {
    const pts = S.drawn.map(([x, z]) => `${x * PX},${H - z * PX}`).join(" ");
    s += `<polygon points="${pts}" fill="#8aa6c1" fill-opacity="0.5" stroke="#24425e"/>`;
    for (const [x, z] of S.drawn) s += `<circle cx="${x * PX}" cy="${H - z * PX}" r="4" fill="#24425e"/>`;
  }
  s += `<circle id="com-dot" cx="${S.com[0] * PX}" cy="${H - S.com[1] * PX}" r="7" fill="#d0021b"/>`;
  svg.innerHTML = s;
}
function gridPoint(ev) {
  const r = $("#grid").getBoundingClientRect();
  const snap = (v) => Math.round(v * 2) / 2;
  return [snap((ev.clientX - r.left) / PX), snap((H - (ev.clientY - r.top)) / PX)];
}
function setupDrawing() {
  const svg = $("#grid");
  let dragging = false, moved = false;
  svg.addEventListener("mousedown", (ev) => {
    if (ev.target.id === "com-dot") { dragging = true; moved = false; }
  });
  svg.addEventListener("mousemove", (ev) => {
    if (!dragging) return;
    S.com = gridPoint(ev); moved = true; drawGrid();
    $("#f-com").value = S.com.join(", ");
  });
  window.addEventListener("mouseup", () => { dragging = false; });
  svg.addEventListener("click", (ev) => {
    if (ev.target.id === "com-dot" || moved) { moved = false; return; }
    S.drawn.push(gridPoint(ev)); drawGrid();
  });
  $("#draw-clear").onclick = () => { S.drawn = []; drawGrid(); };
  $("#draw-use").onclick = () => {
    S.mesh = null;
    const keep = S.table && !S.table.mesh ? S.table : {};
    setTable({ name: "drawn", units: $("#f-units").value, outline: S.drawn.map((p) => p.slice()),
      com: S.com.slice(), thickness: number($("#f-thickness").value), mu_table: keep.mu_table ?? 0.2,
      mu_tip: keep.mu_tip ?? 0.1, target_angle: keep.target_angle ?? 30 }, "part: the drawn outline");
  };
  $("#f-thickness").addEventListener("change", () => { if (S.table && S.table.name === "drawn")
    S.table.thickness = number($("#f-thickness").value); });
  drawGrid();
}

// ------------------------------------------------------------------ design jobs
async function runDesign(alternative) {  // alternative: a design.json rank to build, or undefined
  clearErrors();
  const table = buildTable();
  if (S.table && S.table.name === "drawn") { table.outline = S.drawn.map((p) => p.slice());
    table.thickness = number($("#f-thickness").value); }
  $("#run").disabled = true;
  $("#progress").innerHTML = '<progress></progress> checking the inputs…';
  try {
    const request = { table, mesh: S.mesh, report: $("#opt-report").checked };
    if (Number.isInteger(alternative)) request.alternative = alternative;
    const doc = await api("POST", "/api/jobs", request);
    location.hash = `job=${doc.id}`;
    await follow(doc.id);
  } catch (e) { $("#progress").textContent = ""; showError(e); }
  $("#run").disabled = false;
}

async function follow(id) {
  S.job = id;
  for (;;) {
    const doc = await api("GET", `/api/jobs/${id}`);
    if (S.job !== id) return;
    if (doc.state === "done") { $("#progress").textContent = "done"; showResults(doc); return; }
    if (doc.state === "failed") {
      $("#progress").textContent = "";
      const err = doc.error || {};
      showError({ field: err.field, message: err.message || doc.error });
      return;
    }
    $("#progress").innerHTML = `<progress></progress> ${doc.state}… ${doc.elapsed_s || 0} s ` +
      "(design, jaws, checks, report)";
    await new Promise((r) => setTimeout(r, 600));
  }
}

const fmt = (v) => (v === null || v === undefined ? "—"
  : typeof v === "number" ? Number(v.toPrecision(4)) : v);
const TIPS = [["d_A", "dA"], ["d_A_prime", "dA'"], ["d_B", "dB"], ["d_B_prime", "dB'"], ["x_AB", "xAB"],
  ["x_A_prime_B_prime", "xA'B'"]];

function tipsTable(tips, units) {
  return '<table class="grid"><tr>' + TIPS.map(([, l]) => `<th>${l} (${units})</th>`).join("") +
    "</tr><tr>" +
    TIPS.map(([k]) => `<td class="num" id="tip-${k}">${fmt(tips[k])}</td>`).join("") + "</tr></table>";
}

function showResults(doc) {
  const d = doc.design, id = doc.id, u = d.units;
  $("#results").classList.remove("hidden");
  if (doc.table && !S.table) { S.mesh = doc.mesh || null; setTable(doc.table); }
  let s = "";
  if (d.feasible) {
    const rb = d.robust === true ? " (robust)"
      : d.robust === false ? " (not robust: see design.json robustness)" : "";
    s += `<p id="verdict"><b>Design found${rb}</b> for ${d.part}: ` +
      `dA = <span id="dA">${fmt(d.tips.d_A)}</span> ${u}, ` +
      `target ${fmt(d.target_angle_deg)}°, drive ${d.drive}</p>` + tipsTable(d.tips, u);
    s += "<p>margins: " + Object.entries(d.margins).filter(([, v]) => v !== null)
      .map(([k, v]) => `${k} ${fmt(v)}`).join(", ") + "</p>";
    if (d.design_choice) s += `<p class="note">${d.design_choice}</p>`;
    if (d.checks_ok === false) s += '<p class="err">a jaw check failed (see Checks)</p>';
  } else {
    s += `<p id="verdict"><b>No design</b> for ${d.part}:</p><ul>` +
      d.reasons.map((r) => `<li>${escapeHtml(r)}</li>`).join("") + "</ul>";
  }
  $("#summary").innerHTML = s;
  $("#zip").href = `/api/jobs/${id}/zip`;
  const hasReport = doc.files.includes("report.html");
  $("#report").href = hasReport ? `/api/jobs/${id}/files/report.html` : "#";
  $("#report").style.display = hasReport ? "" : "none";
  $("#figures").style.display = hasReport ? "" : "none";
  if (hasReport) {
    $("#fig-graph").src = `/api/jobs/${id}/figure/graph`;
    $("#fig-grasp").style.display = d.feasible ? "" : "none";
    if (d.feasible) $("#fig-grasp").src = `/api/jobs/${id}/figure/grasp`;
    $("#fig-gif").src = `/api/jobs/${id}/files/grasp.gif`;
  }
  const alts = [{ tips: d.tips, margins: d.margins, score: d.score, rank: d.rank }].concat(d.alternatives || []);
  $("#alternatives").innerHTML = d.feasible ? '<table class="grid"><tr><th>rank</th>' +
    TIPS.map(([, l]) => `<th>${l}</th>`).join("") + "<th>score</th><th></th></tr>" + alts.map((a, i) =>
      `<tr data-alt="${i}" class="${i === 0 ? "picked" : ""}"><td>${fmt(a.rank)}${i === 0 ? " (built)" : ""}</td>` +
      TIPS.map(([k]) => `<td class="num">${fmt(a.tips[k])}</td>`).join("") + `<td>${fmt(a.score)}</td><td>` +
      (i > 0 && Number.isInteger(a.rank) ? `<button class="build-alt" data-rank="${a.rank}">build this ` +
       "design</button>" : "") + "</td></tr>").join("") +
      '</table><p class="hint">click a row to see its tip numbers above; "build this design" makes its jaws, ' +
      "checks and files (a job of its own)</p>" : "none";
  $$("#alternatives tr[data-alt]").forEach((tr) => { tr.onclick = () => {
    $$("#alternatives tr").forEach((r) => r.classList.remove("picked")); tr.classList.add("picked");
    const a = alts[Number(tr.dataset.alt)];
    for (const [k] of TIPS) $(`#tip-${k}`).textContent = fmt(a.tips[k]);
  }; });
  $$("#alternatives button.build-alt").forEach((b) => { b.onclick = (ev) => {
    ev.stopPropagation();
    runDesign(Number(b.dataset.rank));
  }; });
  const c = doc.checks;
  $("#checks").innerHTML = c ? '<table class="grid"><tr><th>check</th><th>ok</th><th>message</th></tr>' +
    c.checks.map((k) => `<tr class="${k.ok ? "" : "bad"}"><td>${escapeHtml(k.name)}</td>` +
      `<td>${k.ok ? "✓" : "✗"}` +
      `</td><td>${escapeHtml(k.message || "")}</td></tr>`).join("") + "</table>" : "no jaws built";
  const styles = ["tips", "swept"].filter((st) => doc.files.includes(`jaw_right_${st}.stl`));
  $(".view3d").style.display = styles.length ? "" : "none";
  if (styles.length) {
    const want = styles.includes(styleChoice()) ? styleChoice() : styles[0];
    $(`input[name=style][value=${want}]`).checked = true;
    VIEW.load(id, want);
  }
}
function styleChoice() { return $("input[name=style]:checked").value; }
const ENTITIES = { "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" };
function escapeHtml(s) { return String(s).replace(/[&<>"]/g, (c) => ENTITIES[c]); }

// ------------------------------------------------------------- the 3D view: WebGL, flat-shaded triangles
const COLORS = {   // RGBA; the part at θ = 0 translucent
  jaw_right: [0.25, 0.45, 0.75, 1], jaw_left: [0.2, 0.6, 0.55, 1], part_theta0: [0.6, 0.6, 0.6, 0.35],
  part_thetad: [0.9, 0.5, 0.15, 1],
};
const VIEW = {
  gl: null, prog: null, meshes: {}, yaw: -0.6, pitch: 0.35, dist: 1, center: [0, 0, 0], radius: 1,
  init() {
    const cv = $("#view");
    try { this.gl = cv.getContext("webgl", { antialias: true }); } catch (e) { this.gl = null; }
    if (this.gl) this.program();
    else $("#view-note").textContent = "WebGL is unavailable in this browser: the jaws are in the zip.";
    let drag = null;
    cv.addEventListener("mousedown", (e) => { drag = [e.clientX, e.clientY]; });
    window.addEventListener("mouseup", () => { drag = null; });
    window.addEventListener("mousemove", (e) => {
      if (!drag) return;
      this.yaw -= (e.clientX - drag[0]) * 0.01;
      this.pitch = Math.max(-1.5, Math.min(1.5, this.pitch + (e.clientY - drag[1]) * 0.01));
      drag = [e.clientX, e.clientY]; this.draw();
    });
    cv.addEventListener("wheel", (e) => {
      e.preventDefault(); this.dist *= e.deltaY > 0 ? 1.1 : 0.9; this.draw();
    }, { passive: false });
  },
  program() {
    const gl = this.gl;
    const vs = `attribute vec3 p; attribute vec3 n; uniform mat4 m; varying float l;
      void main() { gl_Position = m * vec4(p, 1.0);
        l = 0.35 + 0.65 * abs(dot(normalize(n), normalize(vec3(0.4, -0.6, 0.7)))); }`;
    const fs = `precision mediump float; uniform vec4 c; varying float l;
      void main() { gl_FragColor = vec4(c.rgb * l, c.a); }`;
    const sh = (t, src) => {
      const s = gl.createShader(t); gl.shaderSource(s, src); gl.compileShader(s); return s;
    };
    const pr = gl.createProgram();
    gl.attachShader(pr, sh(gl.VERTEX_SHADER, vs)); gl.attachShader(pr, sh(gl.FRAGMENT_SHADER, fs));
    gl.linkProgram(pr); this.prog = pr;
  },
  async load(id, style) {
    const cv = $("#view");
    cv.dataset.loaded = "";
    const doc = await api("GET", `/api/jobs/${id}/scene/${style}`);
    let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity], count = 0;
    this.meshes = {};
    for (const [name, b64] of Object.entries(doc)) {
      const bin = atob(b64), bytes = new Uint8Array(bin.length);
      for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
      const pos = new Float32Array(bytes.buffer), nrm = new Float32Array(pos.length);
      for (let i = 0; i < pos.length; i += 9) {
        const a = [pos[i + 3] - pos[i], pos[i + 4] - pos[i + 1], pos[i + 5] - pos[i + 2]];
        const b = [pos[i + 6] - pos[i], pos[i + 7] - pos[i + 1], pos[i + 8] - pos[i + 2]];
        const n = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
        for (let k = 0; k < 3; k++) nrm.set(n, i + 3 * k);
      }
      for (let i = 0; i < pos.length; i++) {
        lo[i % 3] = Math.min(lo[i % 3], pos[i]); hi[i % 3] = Math.max(hi[i % 3], pos[i]);
      }
      count += pos.length / 9;
      this.meshes[name] = { pos, nrm, n: pos.length / 3 };
      if (this.gl) {
        const gl = this.gl;
        this.meshes[name].pb = gl.createBuffer(); gl.bindBuffer(gl.ARRAY_BUFFER, this.meshes[name].pb);
        gl.bufferData(gl.ARRAY_BUFFER, pos, gl.STATIC_DRAW);
        this.meshes[name].nb = gl.createBuffer(); gl.bindBuffer(gl.ARRAY_BUFFER, this.meshes[name].nb);
        gl.bufferData(gl.ARRAY_BUFFER, nrm, gl.STATIC_DRAW);
      }
    }
    this.center = lo.map((v, i) => (v + hi[i]) / 2);
    this.radius = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2 || 1;
    this.dist = 2.6 * this.radius;
    cv.dataset.style = style; cv.dataset.triangles = count; cv.dataset.loaded = "1";
    cv.dataset.meshes = Object.keys(this.meshes).sort().join(",");
    this.draw();
  },
  matrix() {
    // the eye orbits the scene's centre: yaw about Z (up), pitch above the table's plane
    const cy = Math.cos(this.yaw), sy = Math.sin(this.yaw);
    const cp = Math.cos(this.pitch), sp = Math.sin(this.pitch);
    const c = this.center, d = this.dist;
    const eye = [c[0] + d * cp * sy, c[1] - d * cp * cy, c[2] + d * sp];
    const f = norm(sub(this.center, eye)), r = norm(cross(f, [0, 0, 1])), u = cross(r, f);
    const view = [r[0], u[0], -f[0], 0, r[1], u[1], -f[1], 0, r[2], u[2], -f[2], 0,
      -dot(r, eye), -dot(u, eye), dot(f, eye), 1];
    const cv = $("#view"), a = cv.width / cv.height, t = 1 / Math.tan(0.4), nr = d / 50, fr = d * 4;
    const proj = [t / a, 0, 0, 0, 0, t, 0, 0, 0, 0, (fr + nr) / (nr - fr), -1,
      0, 0, 2 * fr * nr / (nr - fr), 0];
    return mul(proj, view);
  },
  draw() {
    const gl = this.gl;
    if (!gl || !this.prog) return;
    gl.viewport(0, 0, gl.canvas.width, gl.canvas.height);
    gl.clearColor(0.97, 0.975, 0.98, 1); gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST); gl.enable(gl.BLEND); gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
    gl.useProgram(this.prog);
    gl.uniformMatrix4fv(gl.getUniformLocation(this.prog, "m"), false, new Float32Array(this.matrix()));
    const show = { part_theta0: $("#show-0").checked, part_thetad: $("#show-d").checked };
    const order = ["jaw_right", "jaw_left", "part_thetad", "part_theta0"];   // the translucent one last
    for (const name of order) {
      const m = this.meshes[name];
      if (!m || show[name] === false) continue;
      gl.uniform4fv(gl.getUniformLocation(this.prog, "c"), COLORS[name]);
      for (const [attr, buf] of [["p", m.pb], ["n", m.nb]]) {
        const loc = gl.getAttribLocation(this.prog, attr);
        gl.bindBuffer(gl.ARRAY_BUFFER, buf); gl.enableVertexAttribArray(loc);
        gl.vertexAttribPointer(loc, 3, gl.FLOAT, false, 0, 0);
      }
      gl.depthMask(COLORS[name][3] === 1);
      gl.drawArrays(gl.TRIANGLES, 0, m.n);
    }
    gl.depthMask(true);
  },
};
const sub = (a, b) => a.map((v, i) => v - b[i]);
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => { const l = Math.hypot(...a) || 1; return a.map((v) => v / l); };
function mul(a, b) {   // column-major 4x4: a * b
  const o = new Array(16).fill(0);
  for (let c = 0; c < 4; c++) {
    for (let r = 0; r < 4; r++) for (let k = 0; k < 4; k++) o[c * 4 + r] += a[k * 4 + r] * b[c * 4 + k];
  }
  return o;
}

// ------------------------------------------------------------------ wiring
window.addEventListener("DOMContentLoaded", async () => {
  $$(".tabs button").forEach((b) => { b.onclick = () => {
    $$(".tabs button").forEach((x) => x.classList.toggle("on", x === b));
    $$(".tab").forEach((t) => t.classList.toggle("hidden", t.id !== `tab-${b.dataset.tab}`));
  }; });
  $("#load-shipped").onclick = loadShipped;
  $("#partfile").onchange = (e) => e.target.files[0] && uploadPartFile(e.target.files[0]);
  $("#meshfile").onchange = (e) => e.target.files[0] && uploadMesh(e.target.files[0]);
  $("#run").onclick = runDesign;
  $$("input[name=style]").forEach((r) => { r.onchange = () => S.job && VIEW.load(S.job, styleChoice()); });
  $("#show-0").onchange = $("#show-d").onchange = () => VIEW.draw();
  setupDrawing();
  VIEW.init();
  try {
    const parts = await api("GET", "/api/parts");
    $("#shipped").innerHTML = parts.map((p) => `<option>${escapeHtml(p.name)}</option>`).join("");
  } catch (e) { showError(e); }
  const m = location.hash.match(/job=([0-9a-f]{16})/);
  if (m) { $("#progress").textContent = "reopening the job…"; follow(m[1]).catch(showError); }
});
