// teamtree live view: one EventSource, a model updated by each event, drawn at the next frame.
// Trees are built once per agent (SVG) and updated by changing each node's data-state, so an
// update costs what changed, not the tree's size.
"use strict";

const SVG = "http://www.w3.org/2000/svg";
const view = {
  tree: null, agents: new Map(), bars: [], lines: [], question: null, objects: new Map(),
  status: "connecting", t: 0, dirty: new Set(), joints: new Map(), jointsDirty: false, timingDirty: true, scheduled: false,
  // For tests and benchmarks: events applied, frames drawn, the last frame's cost (ms), each
  // frame's cost, and per event the time from the server sending it to the frame that drew it
  // (ms, same machine's clock).
  events: 0, frames: 0, lastFrameMs: 0, frameMs: [], latencyMs: [], pendingSent: [],
  timingDrawnAt: 0,
};
// The panel that shows the tree while no agent works on it.
const PROPOSED = "proposed tree";
// The timing diagram is redrawn at most this often (ms) while the run goes.
const TIMING_EVERY = 250;
window.teamtreeView = view;

function el(tag, attrs, parent) {
  const e = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

function token() {
  const typed = document.getElementById("token").value.trim();
  if (typed) return typed;
  const m = /token=([0-9a-f]+)/.exec(location.hash);
  return m ? m[1] : "";
}

function notice(text) { document.getElementById("notice").textContent = text; }

async function send(path, body) {
  const r = await fetch(path, {
    method: "POST",
    headers: { "Content-Type": "application/json", "Authorization": "Bearer " + token() },
    body: JSON.stringify(body),
  });
  const reply = await r.json().catch(() => ({}));
  notice(r.ok ? "sent" : (reply.error || ("refused: " + r.status)));
  return r.ok;
}

// ---- the tree of one agent ----------------------------------------------------------------

function layout(tree) {
  const nodes = tree.nodes, pos = new Array(nodes.length);
  let leaf = 0, depth = 0;
  const slot = 96, row = 44;
  (function place(id, d) {
    const n = nodes[id];
    depth = Math.max(depth, d);
    if (n.children.length === 0) {
      pos[id] = { x: leaf++ * slot + slot / 2, y: d * row + 16 };
    } else {
      n.children.forEach(c => place(c, d + 1));
      const xs = n.children.map(c => pos[c].x);
      pos[id] = { x: (Math.min(...xs) + Math.max(...xs)) / 2, y: d * row + 16 };
    }
  })(0, 0);
  return { pos, width: Math.max(leaf, 1) * slot, height: (depth + 1) * row };
}

function drawAgent(name) {
  const a = view.agents.get(name);
  const box = document.createElement("div");
  box.className = "agent";
  box.dataset.agent = name;
  const h = document.createElement("h2");
  h.textContent = name + " (" + a.kind + ")";
  box.appendChild(h);
  const { pos, width, height } = view.layout;
  const svg = el("svg", { width, height, viewBox: `0 0 ${width} ${height}` }, box);
  for (const n of view.tree.nodes) {
    if (n.parent !== null) {
      const p = pos[n.parent], c = pos[n.id];
      el("path", { class: "edge", d: `M${p.x},${p.y + 11} L${c.x},${c.y - 11}` }, svg);
    }
  }
  // Who works on a node, on hover (computed then, not on every update).
  svg.addEventListener("mouseover", ev => {
    const g = ev.target.closest && ev.target.closest("g.node");
    if (g) describe(name, g);
  });
  a.elements = view.tree.nodes.map(n => {
    const g = el("g", { class: "node", "data-node": n.id, "data-state": "inactive" }, svg);
    const w = n.kind === "behavior" ? 88 : 48;
    el("rect", { x: pos[n.id].x - w / 2, y: pos[n.id].y - 11, width: w, height: 22 }, g);
    const t = el("text", { x: pos[n.id].x, y: pos[n.id].y }, g);
    t.textContent = n.label.length > 14 ? n.label.slice(0, 13) + "…" : n.label;
    el("title", {}, g);
    return g;
  });
  document.getElementById("trees").appendChild(box);
}

function states(a) {
  const nodes = view.tree.nodes, done = new Set(a.done), s = new Array(nodes.length);
  const isDone = id => {
    const n = nodes[id];
    if (n.kind === "behavior") return done.has(id);
    const kids = n.children.map(isDone);
    return (n.kind === "OR" || n.kind === "SKILL") ? kids.some(x => x) : kids.every(x => x);
  };
  for (const n of nodes) s[n.id] = isDone(n.id) ? "done" : "inactive";
  // What the agent itself calls eligible (a run on the twin says so; DDS and bags do not).
  for (const id of a.eligible || []) if (s[id] === "inactive") s[id] = "active";
  for (const [node, state] of [[a.claim, "claimed"], [a.working, "working"]]) {
    if (node === null || node === undefined) continue;
    s[node] = state;
    for (let p = nodes[node].parent; p !== null; p = nodes[p].parent) {
      if (s[p] === "inactive") s[p] = "active";
    }
  }
  return s;
}

function whoOn(node) {
  const who = [];
  for (const [name, a] of view.agents) {
    if (a.working === node) who.push(name + " works on it");
    else if (a.claim === node) who.push(name + " claims it");
  }
  return who;
}

// Activation level and potential per agent, fetched on hover (at most twice a second).
const levelCache = new Map();

async function levelsOf(name) {
  const c = levelCache.get(name);
  if (c && performance.now() - c.at < 500) return c.levels;
  const r = await fetch("/api/levels?agent=" + encodeURIComponent(name)).catch(() => null);
  const levels = r && r.ok ? await r.json() : null;
  levelCache.set(name, { at: performance.now(), levels });
  return levels;
}

async function describe(name, g) {
  const id = parseInt(g.dataset.node, 10), n = view.tree.nodes[id];
  const who = whoOn(id);
  const text = n.name + " — " + g.dataset.state + " for " + name + (who.length ? "; " + who.join(", ") : "");
  g.lastChild.textContent = text;
  const levels = await levelsOf(name);
  if (levels && levels[id]) {
    g.lastChild.textContent = text + `; activation level ${levels[id][0].toFixed(3)}, potential ${levels[id][1].toFixed(3)}`;
  }
}

function updateAgent(name) {
  const a = view.agents.get(name);
  if (!a.elements) drawAgent(name);
  const s = states(a);
  a.elements.forEach((g, id) => {
    if (g.getAttribute("data-state") !== s[id]) g.setAttribute("data-state", s[id]);
  });
}

// ---- the timing diagram (Fig. 4.5) --------------------------------------------------------

// Bars and marks are drawn once, in seconds, inside a group scaled to the width: as the run
// goes only the scale and the bars under way change. Labels (in pixels) are redrawn with
// `full`, at most every TIMING_EVERY ms.
const timing = { names: null, bars: [], marks: 0 };

function drawTiming(full) {
  const svg = document.getElementById("timing");
  const names = [...view.agents.keys()];
  const lane = 26, left = 90, width = Math.max(svg.clientWidth || 900, 300) - left - 10;
  const end = Math.max(view.t, 10);
  if (timing.names !== names.join(",")) {
    svg.replaceChildren();
    names.forEach((n, i) => {
      el("text", { class: "lane", x: 4, y: i * lane + lane / 2 }, svg).textContent = n;
    });
    timing.scaled = el("g", {}, svg);
    timing.labels = el("g", {}, svg);
    timing.axis = el("text", { class: "lane", x: left, y: names.length * lane + 14 }, svg);
    timing.names = names.join(",");
    timing.bars = [];
    timing.marks = 0;
    svg.setAttribute("height", names.length * lane + 24);
  }
  timing.scaled.setAttribute("transform", `translate(${left},0) scale(${width / end},1)`);
  view.bars.forEach((b, i) => {
    let r = timing.bars[i];
    if (!r) {
      const row = names.indexOf(b.agent);
      if (row < 0) return;
      r = el("rect", {
        class: "bar", "data-bar": i, "data-agent": b.agent,
        x: b.start, y: row * lane + 3, height: lane - 6,
      }, timing.scaled);
      el("title", {}, r);
      timing.bars[i] = r;
    }
    if (r.final) return;
    r.setAttribute("width", Math.max((b.end === null ? view.t : b.end) - b.start, 0.001));
    r.setAttribute("data-outcome", b.outcome || "");
    r.firstChild.textContent =
      `${b.agent}: ${b.label} ${b.start.toFixed(2)}–${b.end === null ? "…" : b.end.toFixed(2)} s ${b.outcome || "under way"}`;
    r.final = b.end !== null;
  });
  for (; timing.marks < view.lines.length; timing.marks++) {
    const l = view.lines[timing.marks];
    const kind = lineKind(l.text), row = names.indexOf(l.agent);
    if (!kind || row < 0) continue;
    const m = el("line", {
      class: "mark " + kind, x1: l.t, x2: l.t, y1: row * lane, y2: row * lane + lane,
    }, timing.scaled);
    el("title", {}, m).textContent = `${l.t.toFixed(2)} s ${l.agent}: ${l.text}`;
  }
  if (full) {
    const px = t => left + (t / end) * width;
    const labels = [];
    view.bars.forEach(b => {
      const row = names.indexOf(b.agent);
      const x0 = px(b.start), x1 = px(b.end === null ? view.t : b.end);
      if (row < 0 || x1 - x0 < 30 || labels.length > 400) return;
      const t = el("text", { class: "barlabel", x: x0 + 3, y: row * lane + lane / 2 });
      t.textContent = b.label.replace(/^PLACE /, "");
      labels.push(t);
    });
    timing.labels.replaceChildren(...labels);
    timing.axis.textContent = `0 – ${end.toFixed(1)} s`;
  }
}

// ---- the rest -----------------------------------------------------------------------------

function drawQuestion() {
  const q = view.question, box = document.getElementById("question");
  box.hidden = !q;
  box.dataset.question = q ? q.id : "";
  if (!q) return;
  document.getElementById("question-robot").textContent = q.robot;
  document.getElementById("question-person").textContent = q.person;
  document.getElementById("question-text").textContent = q.text;
}

// Faults and collisions stand out in the transcript and as marks on the timing diagram.
function lineKind(text) {
  if (/^FAULT/.test(text)) return "fault";
  if (/^COLLISION/.test(text)) return "collision";
  return "";
}

function addLine(l) {
  const li = document.createElement("li");
  li.textContent = `${l.t.toFixed(2)} ${l.agent}: ${l.text}`;
  const kind = lineKind(l.text);
  if (kind) li.className = kind;
  const list = document.getElementById("transcript");
  list.appendChild(li);
  list.scrollTop = list.scrollHeight;
}

// A camera's latest picture: one image per camera, fetched again when a newer one is there
// (not while the last is still loading, so a slow page skips pictures instead of queueing).
function showPicture(camera, seq) {
  const box = document.getElementById("pictures");
  let img = [...box.querySelectorAll("img")].find(i => i.dataset.camera === camera);
  if (!img) {
    const fig = document.createElement("figure");
    img = document.createElement("img");
    img.dataset.camera = camera;
    img.alt = "camera " + camera;
    img.onload = img.onerror = () => {
      img.dataset.loading = "";
      if (img.dataset.wanted !== img.dataset.seq) showPicture(camera, Number(img.dataset.wanted));
    };
    const cap = document.createElement("figcaption");
    cap.textContent = camera;
    fig.append(img, cap);
    box.appendChild(fig);
  }
  img.dataset.wanted = seq;
  if (img.dataset.loading) return;
  img.dataset.loading = "yes";
  img.dataset.seq = seq;
  img.src = `/api/picture?camera=${encodeURIComponent(camera)}&seq=${seq}`;
}

// The arms' joints as last heard, in degrees (a gripper's finger in millimetres).
function drawJoints() {
  const section = document.getElementById("joints-section");
  section.hidden = view.joints.size === 0;
  const body = document.querySelector("#joints tbody");
  body.replaceChildren(...[...view.joints.entries()].sort().map(([name, p]) => {
    const tr = document.createElement("tr");
    tr.dataset.joint = name;
    tr.dataset.position = p;
    const finger = /gripper|finger/.test(name);
    for (const v of [name, finger ? (p * 1000).toFixed(1) + " mm" : (p * 180 / Math.PI).toFixed(1) + "°"]) {
      const td = document.createElement("td");
      td.textContent = v;
      tr.appendChild(td);
    }
    return tr;
  }));
}

function drawObjects() {
  const body = document.querySelector("#objects tbody");
  const rows = [...view.objects.values()].sort((a, b) =>
    (a.person + a.object).localeCompare(b.person + b.object));
  body.replaceChildren(...rows.map(o => {
    const tr = document.createElement("tr");
    tr.dataset.person = o.person; tr.dataset.object = o.object;
    tr.dataset.started = o.started; tr.dataset.done = o.done;
    for (const v of [o.person, o.object, o.sim_score.toFixed(2), o.chance,
                     o.started ? "yes" : "", o.done ? "yes" : ""]) {
      const td = document.createElement("td");
      td.textContent = v;
      tr.appendChild(td);
    }
    return tr;
  }));
}

function frame() {
  view.scheduled = false;
  const t0 = performance.now();
  for (const name of view.dirty) updateAgent(name);
  view.dirty.clear();
  const over = view.status === "finished" || view.status === "stopped";
  const full = over || t0 - view.timingDrawnAt >= TIMING_EVERY;
  if (view.timingDirty) {
    drawTiming(full);
    if (full) view.timingDrawnAt = t0;
    // Labels catch up at the next full redraw.
    view.timingDirty = !full;
    if (!full) schedule();
  }
  const st = document.getElementById("status");
  st.textContent = view.status;
  st.dataset.status = view.status;
  document.getElementById("clock").textContent = `t = ${view.t.toFixed(1)} s`;
  drawQuestion();
  if (view.objectsDirty) drawObjects();
  view.objectsDirty = false;
  if (view.jointsDirty) drawJoints();
  view.jointsDirty = false;
  view.frames++;
  view.lastFrameMs = performance.now() - t0;
  view.frameMs.push(view.lastFrameMs);
  const now = Date.now();
  for (const sent of view.pendingSent) view.latencyMs.push(now - sent);
  view.pendingSent = [];
  if (view.latencyMs.length > 100000) view.latencyMs.splice(0, 50000);
  if (view.frameMs.length > 100000) view.frameMs.splice(0, 50000);
}

function schedule() {
  if (!view.scheduled) { view.scheduled = true; requestAnimationFrame(frame); }
}

function apply(e) {
  view.events++;
  if (e.sent) view.pendingSent.push(e.sent);
  switch (e.type) {
    case "snapshot":
      view.replay = e.replay;
      showReplay(e);
      document.querySelector(".controls").hidden = !e.controls;
      view.tree = e.tree;
      view.layout = layout(e.tree);
      document.getElementById("trees").replaceChildren();
      timing.names = null;
      document.getElementById("transcript").replaceChildren();
      view.agents = new Map(e.agents.map(a => [a.name, a]));
      // Nobody on it yet (a learned tree to confirm, a skill being refined): the tree alone.
      if (view.agents.size === 0) view.agents.set(PROPOSED, { name: PROPOSED, kind: "nobody on it yet", done: [], eligible: [] });
      view.bars = e.bars; view.lines = e.lines; view.question = e.question;
      view.status = e.status; view.t = e.t;
      view.objects = new Map((e.objects || []).map(o => [o.person + "\u0000" + o.object, o]));
      view.objectsDirty = true;
      e.lines.forEach(addLine);
      for (const n of view.agents.keys()) view.dirty.add(n);
      view.joints = new Map(Object.entries(e.joints || {}));
      view.jointsDirty = true;
      document.getElementById("pictures").replaceChildren();
      for (const [camera, seq] of Object.entries(e.pictures || {})) showPicture(camera, seq);
      break;
    case "agent": {
      if (view.agents.delete(PROPOSED)) {
        const box = document.querySelector(`[data-agent="${PROPOSED}"]`);
        if (box) box.remove();
      }
      const old = view.agents.get(e.agent.name);
      if (old) e.agent.elements = old.elements;
      view.agents.set(e.agent.name, e.agent);
      view.dirty.add(e.agent.name);
      view.t = Math.max(view.t, e.agent.t);
      break;
    }
    case "bar": view.bars[e.index] = e.bar; break;
    case "line": view.lines.push(e.line); addLine(e.line); break;
    case "question": view.question = e.question; break;
    case "object":
      view.objects.set(e.object.person + "\u0000" + e.object.object, e.object);
      view.objectsDirty = true;
      break;
    case "status": view.status = e.status; view.t = Math.max(view.t, e.t); break;
    case "clock": view.t = Math.max(view.t, e.t); break;
    case "picture": showPicture(e.camera, e.seq); break;
    case "joints":
      for (const [name, p] of Object.entries(e.joints)) view.joints.set(name, p);
      view.jointsDirty = true;
      break;
  }
  view.timingDirty = true;
  schedule();
}

// ---- a replay: the slider asks the server for the run at another time ---------------------

let seeking = false, wanted = null, playing = null;

async function seekTo(t) {
  wanted = t;
  if (seeking) return;
  seeking = true;
  while (wanted !== null) {
    const at = wanted;
    wanted = null;
    await fetch("/api/seek?t=" + encodeURIComponent(at)).catch(() => {});
  }
  seeking = false;
}

function showReplay(e) {
  const box = document.getElementById("replay");
  box.hidden = !e.replay;
  if (!e.replay) return;
  const s = document.getElementById("seek");
  s.max = e.replay.end;
  if (!seeking) s.value = e.t;
  document.getElementById("seek-at").textContent =
    `${e.t.toFixed(2)} / ${e.replay.end.toFixed(2)} s`;
}

document.getElementById("seek").addEventListener("input", ev => {
  seekTo(parseFloat(ev.target.value));
});
document.getElementById("play").addEventListener("click", () => {
  const button = document.getElementById("play");
  if (playing) { clearInterval(playing); playing = null; button.textContent = "Play"; return; }
  const s = document.getElementById("seek");
  if (parseFloat(s.value) >= parseFloat(s.max)) s.value = 0;
  button.textContent = "Pause";
  playing = setInterval(() => {
    const t = Math.min(parseFloat(s.value) + 0.1, parseFloat(s.max));
    s.value = t;
    seekTo(t);
    if (t >= parseFloat(s.max)) { clearInterval(playing); playing = null; button.textContent = "Play"; }
  }, 100);
});

function connect() {
  const es = new EventSource("/api/events");
  es.onmessage = m => apply(JSON.parse(m.data));
  es.onerror = () => {
    if (view.status !== "finished" && view.status !== "stopped") {
      view.status = "disconnected"; schedule();
    }
  };
}

for (const b of document.querySelectorAll("button[data-action]")) {
  b.addEventListener("click", () => send("/api/control", { action: b.dataset.action }));
}
for (const b of document.querySelectorAll("button[data-answer]")) {
  b.addEventListener("click", () => {
    if (view.question) send("/api/answer", { question: view.question.id, text: b.dataset.answer });
  });
}
connect();
