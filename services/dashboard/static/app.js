// whynav live view: the robot on its floor, its path and reasons, and answers to clicks.
// One WebSocket (/ws) brings a snapshot, then frames of what changed; questions go back on
// it as {"type": "ask", ...}. The map is redrawn on animation frames, only when something
// changed; the floor and the learned model are drawn once into a layer of their own.
"use strict";

const ROBOT_RADIUS = 0.2794;
const ACK = '{"type":"ack"}';
const LAYERS = ["laser", "path", "targets", "plan", "regions", "exits", "doors", "trails",
                "conveyors", "occupancy", "people", "density", "risk", "flow"];
const view = {
  world: null, actions: {}, state: null, path: [], tasks: [], plan: null, model: null,
  occupancy: null, people: null, crowd: null, run: null, decisions: 0, feedLimit: 200,
  pathLimit: 20000,
  selected: null, shown: null, drag: null, layers: {}, asked: 0, waiting: 0,
};
const $ = (id) => document.getElementById(id);
const canvas = $("map");
const ctx = canvas.getContext("2d");
let base = null;        // the floor and the model, drawn once per change
let trail = null;       // the path so far, drawn a new stretch at a time
let trailDrawn = 0;     // points of view.path already in the trail
let baseDirty = true;
let framed = false;     // an animation frame is asked for (the map is drawn only on change)
let socket = null;
let retry = 1000;

// ------------------------------------------------------------------ the socket

function connect() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  socket = new WebSocket(`${scheme}://${location.host}/ws`);
  socket.onopen = () => { retry = 1000; status("live", "live"); };
  socket.onmessage = (event) => {
    for (const message of JSON.parse(event.data)) receive(message);
    socket.send(ACK);       // handled: the server may send the next batch
  };
  socket.onclose = () => {
    status(`disconnected; trying again in ${Math.round(retry / 1000)} s`, "down");
    fetch("/", { method: "HEAD", redirect: "manual" }).then((reply) => {
      if (reply.type === "opaqueredirect") location.href = "/login";
    }).catch(() => {});
    setTimeout(connect, retry);
    retry = Math.min(retry * 2, 10000);
  };
}

function status(text, kind) {
  const element = $("status");
  element.textContent = text;
  element.className = `status ${kind || ""}`;
}

function send(message) {
  if (socket && socket.readyState === WebSocket.OPEN) socket.send(JSON.stringify(message));
}

function receive(message) {
  switch (message.type) {
    case "snapshot": snapshot(message); break;
    case "frame": frame(message); break;
    case "world": view.world = message.world; baseDirty = true; break;
    case "model": view.model = message.model; baseDirty = true; break;
    case "occupancy": setOccupancy(message.occupancy); break;
    case "crowd": view.crowd = message.crowd; baseDirty = true; crowdNote(); break;
    case "answer": case "error": answered(message); break;
    default: break;
  }
  redraw();
}

// Ask for one animation frame; none is asked for while nothing changes, so an idle page
// costs the browser nothing.
function redraw(base) {
  if (base) baseDirty = true;
  if (!framed) { framed = true; requestAnimationFrame(draw); }
}

function snapshot(message) {
  view.feedLimit = message.limits.feed;
  view.pathLimit = message.limits.path;
  view.actions = message.actions || {};
  view.world = message.world;
  view.run = message.run;
  view.state = message.state;
  view.path = message.path || [];
  trailDrawn = 0;
  view.tasks = message.tasks || [];
  view.plan = message.plan;
  view.model = message.model;
  view.people = message.people || null;
  view.crowd = message.crowd || null;
  crowdNote();
  view.decisions = message.decisions || 0;
  $("logout").hidden = !message.login;
  setOccupancy(message.occupancy);
  $("feed").replaceChildren();
  addFeed(message.feed || []);
  $("feed-note").textContent = "";
  baseDirty = true;
  progress();
}

function frame(message) {
  if (message.state) view.state = message.state;
  if (message.people) view.people = message.people;
  if (message.path) {
    view.path.push(...message.path);
    if (view.path.length > view.pathLimit) {
      view.path = view.path.filter((_, i) => i % 2 === 0);
      trailDrawn = 0;
    }
  }
  if (message.tasks) view.tasks.push(...message.tasks);
  if ("plan" in message) view.plan = message.plan;
  if (message.run) view.run = message.run;
  if (message.decisions) view.decisions = message.decisions;
  if (message.feed) {
    addFeed(message.feed);
    const newest = message.feed[message.feed.length - 1];
    if (newest) say(newest.why, false);
  }
  if (message.skipped) $("feed-note").textContent = `(${message.skipped} went by too fast to show)`;
  if (message.tasks || message.run || message.decisions || message.state) progress();
}

function crowdNote() {
  const crowd = view.crowd;
  $("crowd-note").textContent = crowd
    ? `Crowd model (${crowd.learner}): ${crowd.observations} observations, revision ${crowd.revision}.`
    : "";
}

function setOccupancy(grid) {
  view.occupancy = null;
  if (grid) {
    const bytes = Uint8Array.from(atob(grid.cells), (c) => c.charCodeAt(0));
    const image = new ImageData(grid.width, grid.height);
    for (let i = 0; i < bytes.length; i++) {
      const row = grid.height - 1 - Math.floor(i / grid.width);   // y grows upwards
      const at = 4 * (row * grid.width + (i % grid.width));
      const shade = bytes[i] === 2 ? [70, 80, 90, 255] : bytes[i] === 1 ? [235, 245, 235, 255]
        : [0, 0, 0, 0];
      image.data.set(shade, at);
    }
    const layer = document.createElement("canvas");
    layer.width = grid.width; layer.height = grid.height;
    layer.getContext("2d").putImageData(image, 0, 0);
    view.occupancy = { grid, layer };
  }
  $("layer-notes").textContent = view.occupancy ? ""
    : "No occupancy grid: the controller serves one when it plans (tier 2).";
  baseDirty = true;
}

// ------------------------------------------------------------------ progress and feed

function targets() {
  // task index -> {target, kind}: the latest event of each target
  const byTask = new Map();
  for (const event of view.tasks) {
    if (event.kind === "mission_done") continue;
    const known = byTask.get(event.task) || { target: null, kind: "started" };
    if (event.target) known.target = event.target;
    known.kind = event.kind;
    byTask.set(event.task, known);
  }
  return byTask;
}

function progress() {
  const byTask = targets();
  const reached = [...byTask.values()].filter((t) => t.kind === "reached").length;
  const total = (view.run && view.run.targets) || byTask.size;
  const done = view.tasks.some((e) => e.kind === "mission_done");
  const current = [...byTask.entries()].find(([, t]) => t.kind === "started");
  let text = total ? `${reached} of ${total} targets reached` : "waiting for the robot…";
  if (current && !done) text += ` · on target ${current[0] + 1}`;
  if (done) text += " · mission done";
  if (view.decisions) text += ` · ${view.decisions} decisions`;
  $("progress-text").textContent = text;
  const state = view.state;
  $("robot").textContent = state
    ? `robot at (${state.pose[0].toFixed(1)}, ${state.pose[1].toFixed(1)}) facing ${degrees(state.pose[2])}`
    : "";
  $("progress-bar").style.width = total ? `${(100 * reached) / total}%` : "0";
}

// The tag Why gave the decision, worded from the same fact as its sentence; a line from an
// older Why, without one, is tagged by its tier.
function tierWords(item) {
  if (item.decided_by) return item.decided_by;
  if (item.tier === "victory") return "tier 1: target in sight";
  if (item.tier === "enforcer") return "tier 1: waypoint in sight";
  if (item.tier === "tier3" && !item.voted) return "tier 1: only waiting";
  return "tier 3: Advisors voted";
}

// Lines go newest first by decision id, not by arrival: explanations made while the Why
// service catches up arrive after later ones. `items` come ascending by id (the server keeps
// them so); those newer than the top line, the usual case, are put on in one go.
function addFeed(items) {
  if (!items.length) return;
  const feed = $("feed");
  const top = feed.firstElementChild ? Number(feed.firstElementChild.dataset.decision) : -Infinity;
  const fresh = document.createDocumentFragment();
  for (let i = items.length - 1; i >= 0; i--) {
    if (items[i].n > top) fresh.append(feedLine(items[i]));
    else placeLine(feed, feedLine(items[i]));
  }
  feed.prepend(fresh);
  while (feed.children.length > view.feedLimit) feed.lastElementChild.remove();
}

function placeLine(feed, line) {
  const n = Number(line.dataset.decision);
  for (const other of feed.children) {
    const m = Number(other.dataset.decision);
    if (m === n) { other.replaceWith(line); return; }
    if (m < n) { feed.insertBefore(line, other); return; }
  }
  feed.append(line);
}

function feedLine(item) {
  const line = document.createElement("li");
  line.dataset.decision = String(item.n);
  line.dataset.pose = JSON.stringify(item.pose);
  line.dataset.action = item.action;
  if (view.selected === item.n) line.classList.add("selected");
  const head = document.createElement("div");
  head.className = "head";
  const target = item.task === null || item.task === undefined ? "" : ` target ${item.task + 1}:`;
  head.textContent = `#${item.n}${target} ${item.doing}`;
  const tier = document.createElement("span");
  tier.className = "tier";
  tier.textContent = tierWords(item);
  head.append(tier);
  const why = document.createElement("div");
  why.className = "why";
  why.textContent = item.why;
  line.append(head, why);
  return line;
}

// ------------------------------------------------------------------ questions and answers

function ask(question) {
  view.asked += 1;
  question.type = "ask";
  question.id = view.asked;
  send(question);
  $("answer").replaceChildren(paragraph("asking…", "quiet"));
}

function paragraph(text, kind, label) {
  const p = document.createElement("p");
  if (kind) p.className = kind;
  if (label) {
    const b = document.createElement("span");
    b.className = "label";
    b.textContent = `${label} `;
    p.append(b);
  }
  p.append(document.createTextNode(text));
  return p;
}

function degrees(theta) {
  return `${Math.round(((theta * 180) / Math.PI) % 360 + 360) % 360}°`;
}

function words(action) {
  return (view.actions[action] && view.actions[action].ing) || action || "?";
}

// What each answer to a question in words is labelled with (the reply's `answers` key).
const SITUATION = [["target", "Where to?"], ["distance", "How far?"], ["place", "Where are we?"],
                   ["progress", "How is it going?"], ["learned", "What do I know?"],
                   ["clarify", ""], ["unknown", ""]];

// What a question in words was taken for, in a few words: "why not turn left".
function takenAs(understood) {
  const names = { why_not: "why not", what_if: "what if", confidence: "how sure", plan: "why this way",
                  route: "which way", target: "where to", distance: "how far", place: "where",
                  progress: "how it goes", learned: "what I know", clarify: "asking back",
                  unknown: "not a question I can answer" };
  let said = names[understood.question] || understood.question;
  if (understood.question === "why_not" && understood.alternative) said += ` ${words(understood.alternative)}`;
  return said;
}

function answered(message) {
  if (message.id !== view.asked) return;      // an answer to an older question
  const box = $("answer");
  box.replaceChildren();
  if (message.type === "error") {
    box.append(paragraph(message.message, "error"));
    return;
  }
  const e = message.explanation;
  const asked = message.asked;
  const answers = e.answers || {};
  const understood = e.understood || null;
  const question = understood ? understood.question : asked.question;
  if (question === "what_if") {
    const [x, y, theta] = understood && e.pose ? e.pose : [asked.x, asked.y, asked.theta];
    box.append(paragraph(`at (${x.toFixed(1)}, ${y.toFixed(1)}) facing ${degrees(theta)}`,
      "", "What if I were"));
    view.shown = { pose: [x, y, theta], action: e.action, whatIf: true };
  } else if (e.decision) {
    const where = e.pose ? ` at (${e.pose[0].toFixed(1)}, ${e.pose[1].toFixed(1)})` : "";
    box.append(paragraph(`${words(e.action)}${where}`, "", `#${e.decision}:`));
    view.shown = e.pose ? { pose: e.pose, action: e.action, whatIf: false } : null;
  }
  if (answers.what_if) box.append(paragraph(answers.what_if, "what-if", "What would I do?"));
  if (answers.why) box.append(paragraph(answers.why, "why", "Why?"));
  if (answers.confidence) box.append(paragraph(answers.confidence, "sure", "How sure?"));
  if (answers.route) box.append(paragraph(answers.route, "route", "Which way?"));
  if (answers.route_alternative) box.append(paragraph(answers.route_alternative, "route"));
  if (answers.plan) {
    box.append(paragraph(answers.plan.why, "plan", "Why this way?"));
    for (const more of [answers.plan.confidence, answers.plan.preference, answers.plan.why_not]) {
      if (more) box.append(paragraph(more, "plan"));
    }
  }
  for (const [key, label] of SITUATION) {
    if (answers[key]) box.append(paragraph(answers[key], key, label));
  }
  if (answers.why_not && answers.why_not.length) whyNot(box, answers.why_not, e);
  if (understood) box.append(paragraph(`(taken as ${takenAs(understood)})`, "quiet taken"));
  say(e.text, true);
  redraw();
}

// ------------------------------------------------------------------ speaking answers

// The browser's own voice (speechSynthesis) reads answers and new decisions while the
// "speak answers" box is ticked: an answer to a question at once, a decision only when the
// voice is free (the robot decides faster than anyone speaks: the newest is said).
const speech = { on: false };

function canSpeak() {
  return "speechSynthesis" in window && typeof window.SpeechSynthesisUtterance === "function";
}

function say(text, urgent) {
  if (!speech.on || !text || !canSpeak()) return;
  const voice = window.speechSynthesis;
  if (urgent) voice.cancel();
  else if (voice.speaking || voice.pending) return;
  voice.speak(new SpeechSynthesisUtterance(text));
}

$("speak").disabled = !canSpeak();
if (!canSpeak()) $("speak").parentElement.title = "this browser cannot speak";
$("speak").addEventListener("change", () => {
  speech.on = $("speak").checked;
  if (!speech.on && canSpeak()) window.speechSynthesis.cancel();
});

function whyNot(box, lines, e) {
  box.append(paragraph("", "", "Why not…"));
  const list = document.createElement("ul");
  list.className = "why-not";
  for (const line of lines) {
    const item = document.createElement("li");
    item.dataset.alternative = line.action;
    const name = document.createElement("span");
    name.className = "label";
    name.textContent = `${words(line.action)}? `;
    item.append(name, document.createTextNode(line.text));
    list.append(item);
  }
  box.append(list);
  if (lines.length > 1 && e.decision) {
    const label = document.createElement("label");
    label.textContent = "Only one alternative: ";
    const pick = document.createElement("select");
    pick.id = "alternative";
    pick.append(new Option("choose…", ""));
    for (const line of lines) pick.append(new Option(words(line.action), line.action));
    pick.onchange = () => {
      if (pick.value) ask({ question: "why_not", decision: e.decision, alternative: pick.value });
    };
    label.append(pick);
    box.append(label);
  }
}

function select(line) {
  for (const other of document.querySelectorAll("#feed li.selected")) other.classList.remove("selected");
  line.classList.add("selected");
  view.selected = Number(line.dataset.decision);
  ask({ question: "all", decision: view.selected });
}

$("feed").addEventListener("click", (event) => {
  const line = event.target.closest("li[data-decision]");
  if (line) select(line);
});

$("ask").addEventListener("submit", (event) => {
  event.preventDefault();
  const text = $("question").value.trim();
  if (!text) return;
  const question = { text };
  if (view.selected !== null) question.decision = view.selected;
  ask(question);
});

for (const name of LAYERS) {
  const box = $(`layer-${name}`);
  view.layers[name] = box.checked;
  box.addEventListener("change", () => { view.layers[name] = box.checked; redraw(true); });
}

// ------------------------------------------------------------------ the map: clicks

function fit() {
  const b = view.world ? view.world.bounds : [0, 0, 10, 10];
  const w = canvas.width, h = canvas.height, margin = 12 * devicePixelRatio;
  const scale = Math.min((w - 2 * margin) / (b[2] - b[0]), (h - 2 * margin) / (b[3] - b[1]));
  const ox = (w - scale * (b[2] - b[0])) / 2, oy = (h - scale * (b[3] - b[1])) / 2;
  return {
    scale,
    x: (x) => ox + (x - b[0]) * scale,
    y: (y) => oy + (b[3] - y) * scale,
    back: (px, py) => [(px - ox) / scale + b[0], b[3] - (py - oy) / scale],
  };
}

function pointer(event) {
  const box = canvas.getBoundingClientRect();
  return [(event.clientX - box.left) * devicePixelRatio, (event.clientY - box.top) * devicePixelRatio];
}

canvas.addEventListener("pointerdown", (event) => {
  if (!view.world) return;
  view.drag = { from: pointer(event), to: pointer(event) };
  canvas.setPointerCapture(event.pointerId);
});
canvas.addEventListener("pointermove", (event) => {
  if (view.drag) { view.drag.to = pointer(event); redraw(); }
});
canvas.addEventListener("pointerup", (event) => {
  if (!view.drag) return;
  const t = fit();
  const [fx, fy] = view.drag.from, [tx, ty] = pointer(event);
  // a place on the floor to the centimetre: what the answer and any error will say back
  const [x, y] = t.back(fx, fy).map((v) => Math.round(v * 100) / 100);
  const dragged = Math.hypot(tx - fx, ty - fy) > 8 * devicePixelRatio;
  const theta = dragged ? Math.atan2(fy - ty, tx - fx) : (view.state ? view.state.pose[2] : 0);
  view.drag = null;
  view.shown = { pose: [x, y, theta], action: null, whatIf: true };
  ask({ question: "what_if", x, y, theta });
});

// ------------------------------------------------------------------ the map: drawing

function resize() {
  const box = canvas.getBoundingClientRect();
  const w = Math.max(1, Math.round(box.width * devicePixelRatio));
  const h = Math.max(1, Math.round(box.height * devicePixelRatio));
  if (canvas.width !== w || canvas.height !== h) {
    canvas.width = w; canvas.height = h; redraw(true);
  }
}
new ResizeObserver(resize).observe(canvas);

function drawBase(t) {
  base = base || document.createElement("canvas");
  base.width = canvas.width; base.height = canvas.height;
  const g = base.getContext("2d");
  g.fillStyle = "#fff";
  g.fillRect(0, 0, base.width, base.height);
  if (!view.world) return;
  const px = devicePixelRatio;
  if (view.layers.occupancy && view.occupancy) {
    const grid = view.occupancy.grid;
    g.imageSmoothingEnabled = false;
    g.drawImage(view.occupancy.layer, t.x(grid.origin[0]), t.y(grid.origin[1] + grid.height * grid.resolution),
      grid.width * grid.resolution * t.scale, grid.height * grid.resolution * t.scale);
  }
  drawCrowd(g, t);
  const model = view.model;
  if (model && view.layers.conveyors) {
    const cell = model.conveyor_cell, most = Math.max(1, ...model.conveyors.map((c) => c[2]));
    for (const [ix, iy, count] of model.conveyors) {
      g.fillStyle = `rgba(230, 140, 30, ${0.15 + (0.6 * count) / most})`;
      g.fillRect(t.x(ix * cell), t.y((iy + 1) * cell), cell * t.scale, cell * t.scale);
    }
  }
  g.strokeStyle = "#25323b";
  g.lineWidth = 2 * px;
  g.lineCap = "round";
  g.beginPath();
  for (const [x1, y1, x2, y2] of view.world.walls) { g.moveTo(t.x(x1), t.y(y1)); g.lineTo(t.x(x2), t.y(y2)); }
  g.stroke();
  if (!model) return;
  if (view.layers.trails) {
    g.strokeStyle = "rgba(200, 110, 20, 0.55)";
    g.lineWidth = 1.5 * px;
    for (const trail of model.trails) polyline(g, t, trail);
  }
  for (const region of model.regions) {
    const cx = t.x(region.x), cy = t.y(region.y), r = region.r * t.scale;
    if (view.layers.regions) {
      g.fillStyle = "rgba(60, 130, 200, 0.08)";
      g.strokeStyle = "rgba(60, 130, 200, 0.6)";
      g.lineWidth = px;
      g.beginPath(); g.arc(cx, cy, r, 0, 2 * Math.PI); g.fill(); g.stroke();
    }
    const angles = region.exits.map(([x, y]) => Math.atan2(-(y - region.y), x - region.x));
    if (view.layers.doors) {
      g.strokeStyle = "rgba(40, 150, 80, 0.9)";
      g.lineWidth = 4 * px;
      for (const [start, end] of region.doors) {
        if (start >= angles.length || end >= angles.length) continue;
        let a = angles[start], b = angles[end];
        let sweep = b - a;
        while (sweep <= -Math.PI) sweep += 2 * Math.PI;
        while (sweep > Math.PI) sweep -= 2 * Math.PI;
        if (sweep < 0) [a, b] = [b, a];
        g.beginPath(); g.arc(cx, cy, r, a, a + Math.abs(sweep)); g.stroke();
      }
    }
    if (view.layers.exits) {
      g.fillStyle = "rgba(30, 90, 160, 0.9)";
      for (const [x, y] of region.exits) { g.beginPath(); g.arc(t.x(x), t.y(y), 2.5 * px, 0, 2 * Math.PI); g.fill(); }
    }
  }
}

// The crowd model's layers under the floor's walls: density (blue) and risk (red) as cells
// shaded by their share of the largest, the flow as an arrow per cell in its strongest
// direction (0 east, 1 north-east, ...), longer the more people walked that way.
function drawCrowd(g, t) {
  const crowd = view.crowd;
  if (!crowd) return;
  const [ox, oy] = crowd.origin, c = crowd.cell, w = crowd.width;
  const shade = (values, rgb) => {
    const most = Math.max(1e-9, ...values);
    values.forEach((v, k) => {
      if (v <= 0) return;
      const i = Math.floor(k / w), j = k % w;
      g.fillStyle = `rgba(${rgb}, ${0.08 + (0.5 * v) / most})`;
      g.fillRect(t.x(ox + j * c), t.y(oy + (i + 1) * c), c * t.scale, c * t.scale);
    });
  };
  if (view.layers.density) shade(crowd.density, "40, 90, 200");
  if (view.layers.risk && crowd.risk.length) shade(crowd.risk, "200, 40, 40");
  if (view.layers.flow && crowd.flow.length) {
    const most = Math.max(1e-9, ...crowd.flow.map((f) => f[2]));
    g.strokeStyle = "rgba(40, 120, 60, 0.85)"; g.lineWidth = 1.5 * devicePixelRatio;
    for (const [k, d, v] of crowd.flow) {
      const i = Math.floor(k / w), j = k % w, a = (d * Math.PI) / 4;
      const cx = ox + (j + 0.5) * c, cy = oy + (i + 0.5) * c, r = (0.2 + (0.3 * v) / most) * c;
      const x0 = cx - r * Math.cos(a), y0 = cy - r * Math.sin(a);
      const x1 = cx + r * Math.cos(a), y1 = cy + r * Math.sin(a);
      g.beginPath(); g.moveTo(t.x(x0), t.y(y0)); g.lineTo(t.x(x1), t.y(y1)); g.stroke();
      g.beginPath(); g.arc(t.x(x1), t.y(y1), 2 * devicePixelRatio, 0, 2 * Math.PI); g.stroke();
    }
  }
}

// Everyone on the floor, each a disc of their radius with a line in their walking direction.
function drawPeople(t) {
  const people = view.people;
  if (!people || !view.layers.people) return;
  const px = devicePixelRatio;
  ctx.lineWidth = 1.2 * px;
  for (const [, x, y, heading, speed, radius] of people.people) {
    const r = Math.max(radius * t.scale, 2.5 * px);
    ctx.fillStyle = "rgba(230, 126, 34, 0.75)"; ctx.strokeStyle = "rgba(140, 70, 10, 0.9)";
    ctx.beginPath(); ctx.arc(t.x(x), t.y(y), r, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
    if (speed > 0.05) {
      const reach = r + Math.min(1.5, speed) * 0.6 * t.scale;
      ctx.beginPath(); ctx.moveTo(t.x(x), t.y(y));
      ctx.lineTo(t.x(x) + reach * Math.cos(heading), t.y(y) - reach * Math.sin(heading));
      ctx.stroke();
    }
  }
}

function polyline(g, t, points, from = 0) {
  if (points.length - from < 2) return;
  g.beginPath();
  g.moveTo(t.x(points[from][0]), t.y(points[from][1]));
  for (let i = from + 1; i < points.length; i++) g.lineTo(t.x(points[i][0]), t.y(points[i][1]));
  g.stroke();
}

function ring(t, x, y, radius, colour, width) {
  ctx.strokeStyle = colour;
  ctx.lineWidth = width * devicePixelRatio;
  ctx.beginPath(); ctx.arc(t.x(x), t.y(y), radius * devicePixelRatio, 0, 2 * Math.PI); ctx.stroke();
}

function robotAt(t, pose, fill, stroke) {
  const [x, y, theta] = pose;
  const r = Math.max(ROBOT_RADIUS * t.scale, 4 * devicePixelRatio);
  ctx.fillStyle = fill; ctx.strokeStyle = stroke; ctx.lineWidth = 1.5 * devicePixelRatio;
  ctx.beginPath(); ctx.arc(t.x(x), t.y(y), r, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
  ctx.beginPath(); ctx.moveTo(t.x(x), t.y(y));
  ctx.lineTo(t.x(x) + 1.6 * r * Math.cos(theta), t.y(y) - 1.6 * r * Math.sin(theta)); ctx.stroke();
}

function drawAction(t, pose, action, colour) {
  const entry = view.actions[action];
  if (!entry) return;
  const [x, y, theta] = pose;
  ctx.strokeStyle = colour; ctx.fillStyle = colour; ctx.lineWidth = 3 * devicePixelRatio;
  if (entry.kind === "forward") {
    const ex = x + entry.magnitude * Math.cos(theta), ey = y + entry.magnitude * Math.sin(theta);
    ctx.beginPath(); ctx.moveTo(t.x(x), t.y(y)); ctx.lineTo(t.x(ex), t.y(ey)); ctx.stroke();
    const head = 8 * devicePixelRatio;
    const a = Math.atan2(-(ey - y), ex - x);
    ctx.beginPath(); ctx.moveTo(t.x(ex), t.y(ey));
    ctx.lineTo(t.x(ex) - head * Math.cos(a - 0.4), t.y(ey) - head * Math.sin(a - 0.4));
    ctx.lineTo(t.x(ex) - head * Math.cos(a + 0.4), t.y(ey) - head * Math.sin(a + 0.4));
    ctx.fill();
  } else if (entry.kind === "left" || entry.kind === "right") {
    const r = Math.max(0.6 * t.scale, 14 * devicePixelRatio);
    const sweep = entry.kind === "left" ? entry.magnitude : -entry.magnitude;
    ctx.beginPath();
    ctx.arc(t.x(x), t.y(y), r, -theta, -(theta + sweep), sweep > 0);
    ctx.stroke();
  } else {
    ring(t, x, y, 10, colour, 3);
  }
}

function drawTrail(t) {
  // Only the stretch since the last frame is stroked; everything again when the map changed.
  if (!trail || trail.width !== canvas.width || trail.height !== canvas.height) {
    trail = trail || document.createElement("canvas");
    trail.width = canvas.width; trail.height = canvas.height; trailDrawn = 0;
  }
  const g = trail.getContext("2d");
  if (trailDrawn === 0) g.clearRect(0, 0, trail.width, trail.height);
  g.strokeStyle = "rgb(70, 90, 200)"; g.lineWidth = 2 * devicePixelRatio;
  g.lineJoin = "round"; g.lineCap = "round";
  polyline(g, t, view.path, Math.max(0, trailDrawn - 1));
  trailDrawn = view.path.length;
}

function draw() {
  framed = false;
  const t = fit();
  if (baseDirty) { drawBase(t); baseDirty = false; trailDrawn = 0; }
  ctx.drawImage(base, 0, 0);
  if (view.layers.path && view.world) { drawTrail(t); ctx.drawImage(trail, 0, 0); }
  if (!view.world) {
    ctx.fillStyle = "#6b7b88"; ctx.font = `${14 * devicePixelRatio}px sans-serif`;
    ctx.fillText("waiting for the simulator's floor…", 20, 30 * devicePixelRatio);
    return;
  }
  const px = devicePixelRatio;
  if (view.layers.targets) {
    for (const [, target] of targets()) {
      if (!target.target) continue;
      const [x, y] = target.target;
      const colour = target.kind === "reached" ? "#2f9a55" : target.kind === "abandoned" ? "#c0392b" : "#e67e22";
      ring(t, x, y, target.kind === "started" ? 9 : 6, colour, target.kind === "started" ? 3 : 2);
    }
  }
  const state = view.state;
  if (view.layers.plan && view.plan) {
    const plan = view.plan;
    if (plan.alternative_waypoints.length) {
      ctx.setLineDash([6 * px, 5 * px]); ctx.strokeStyle = "rgba(120, 120, 120, 0.8)"; ctx.lineWidth = 2 * px;
      polyline(ctx, t, state ? [state.pose, ...plan.alternative_waypoints] : plan.alternative_waypoints);
      ctx.setLineDash([]);
    }
    const ahead = plan.waypoints.slice(plan.current);
    ctx.strokeStyle = "rgba(150, 40, 170, 0.9)"; ctx.lineWidth = 2.5 * px;
    polyline(ctx, t, state ? [state.pose, ...ahead] : ahead);
    ctx.fillStyle = "rgba(150, 40, 170, 0.9)";
    ctx.font = `${11 * px}px sans-serif`;
    plan.waypoints.forEach(([x, y, landmark], i) => {
      ctx.beginPath(); ctx.arc(t.x(x), t.y(y), (i === plan.current ? 5 : 3.5) * px, 0, 2 * Math.PI); ctx.fill();
      if (landmark) ctx.fillText(landmark, t.x(x) + 6 * px, t.y(y) - 6 * px);
    });
  }
  if (state && view.layers.laser) {
    const [x, y, theta] = state.pose;
    ctx.fillStyle = "rgba(220, 60, 60, 0.10)"; ctx.beginPath(); ctx.moveTo(t.x(x), t.y(y));
    const hits = [];
    state.ranges.forEach((r, i) => {
      const a = theta + state.angle_min + i * state.angle_increment;
      const hx = t.x(x + r * Math.cos(a)), hy = t.y(y + r * Math.sin(a));
      ctx.lineTo(hx, hy);
      if (r < state.range_max) hits.push([hx, hy]);
    });
    ctx.closePath(); ctx.fill();
    ctx.fillStyle = "rgba(200, 40, 40, 0.8)";
    for (const [hx, hy] of hits) ctx.fillRect(hx - px, hy - px, 2 * px, 2 * px);
  }
  drawPeople(t);
  if (state) robotAt(t, state.pose, "#2f6f9f", "#163a55");
  if (view.shown) {
    const colour = view.shown.whatIf ? "rgba(230, 126, 34, 0.95)" : "rgba(20, 140, 120, 0.95)";
    robotAt(t, view.shown.pose, "rgba(255, 255, 255, 0.8)", colour);
    if (view.shown.action) drawAction(t, view.shown.pose, view.shown.action, colour);
  }
  if (view.drag) {
    const [fx, fy] = view.drag.from, [tx, ty] = view.drag.to;
    ctx.strokeStyle = "#e67e22"; ctx.lineWidth = 2 * px;
    ctx.beginPath(); ctx.moveTo(fx, fy); ctx.lineTo(tx, ty); ctx.stroke();
  }
}

resize();
connect();
redraw(true);
