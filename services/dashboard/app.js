// robopool operator dashboard: draws the table (SVG, table frame in metres, y up),
// loads racks, simulates strokes and shows plans.  No build step, no dependencies.
// Follows a table live: its plan events over server-sent events (read with fetch, so the
// bearer token goes along), its history, the opponent's model, the chosen stroke animated.
// The planned stroke (cue, ghost ball, aim line, pocket; the runners-up faint) stays drawn
// from the state it was planned for, before, during and after its animation; "Replay" plays
// it again.  The table list follows every table's plan events (/v1/events); a followed
// table's latest plan is drawn at once, and a newer plan cuts the animation of the one
// before (skip to the newest, never a queue).
// Public entry points (window): showPlan(planResponse), and robopool.{loadRack,
// simulateStroke, requestPlan, playChosen, replay, renderState, follow, state} for
// operators' consoles and the browser test.
"use strict";

(() => {
  const SVG_NS = "http://www.w3.org/2000/svg";
  const RAIL = 0.12; // m of wooden rail drawn around the cushion noses
  const CUSHION_DEPTH = 0.045; // m from the nose line back to the rail
  const COLOURS = {
    0: "#f8f6ef", 1: "#f5c400", 2: "#1f4fbf", 3: "#d62a2a", 4: "#5b2a86", 5: "#f07b14",
    6: "#138a43", 7: "#7a1f1f", 8: "#111111",
  };
  const colourOf = (id) => COLOURS[id <= 8 ? id : id - 8];

  const $ = (id) => document.getElementById(id);
  const svg = $("table");
  const layers = {
    table: $("layer-table"), paths: $("layer-paths"), plan: $("layer-plan"), balls: $("layer-balls"),
  };

  const app = {
    geometry: null, // GeometryResponse of the current preset
    state: null, // GameStateIn-shaped object currently drawn
    lastSimulation: null,
    lastPlan: null,
    lastPlayed: null, // {start, result}: what "Replay" animates again
    animating: false,
    shown: [], // plan ids drawn by following, in order
    completed: [], // animations that ran to their end (plan id, or null for a plain stroke)
    cut: [], // animations cut short by a newer plan
    animationS: 4, // an animation takes at most this long (s of wall clock)...
    minSpeedUp: 1, // ...and runs at least this fast (1: real time; below 1, slow motion)
  };
  let animationId = 0; // the running animation's number: a newer one stops it

  // ---------------------------------------------------------------- HTTP

  // One request; resolves to the JSON body (and, with full = true, {status, headers, data}).
  async function api(method, path, body, full = false) {
    const headers = { Accept: "application/json" };
    const token = $("api-token").value.trim();
    if (token) headers.Authorization = `Bearer ${token}`;
    if (body !== undefined) headers["Content-Type"] = "application/json";
    const resp = await fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
    const data = await resp.json().catch(() => null);
    if (!resp.ok) throw new Error(describeError(resp.status, data));
    return full ? { status: resp.status, headers: resp.headers, data } : data;
  }

  const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

  function describeError(code, data) {
    if (data && Array.isArray(data.detail)) {
      return `${code}: ` + data.detail.map((d) => `${d.loc.join(".")}: ${d.msg}`).join("; ");
    }
    if (data && data.status === "failed") return `${code}: plan failed: ${data.error}`;
    return `${code}: ${data && data.detail ? data.detail : "request failed"}`;
  }

  function setStatus(text, isError = false) {
    const el = $("status");
    el.textContent = text;
    el.classList.toggle("error", isError);
  }

  // ---------------------------------------------------------------- SVG helpers

  const sy = (y) => app.geometry.width - y; // table y (up) -> SVG y (down)

  function el(name, attrs = {}, parent = null) {
    const node = document.createElementNS(SVG_NS, name);
    for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
    if (parent) parent.appendChild(node);
    return node;
  }

  const clear = (layer) => { while (layer.firstChild) layer.removeChild(layer.firstChild); };
  const fmt = (v, d = 2) => Number(v).toFixed(d);

  // ---------------------------------------------------------------- the table

  function drawTable(geo) {
    const { length: L, width: W } = geo;
    svg.setAttribute("viewBox", `${-RAIL} ${-RAIL} ${L + 2 * RAIL} ${W + 2 * RAIL}`);
    const g = layers.table;
    clear(g);
    const defs = el("defs", {}, g);
    const clip = el("clipPath", { id: "ball-clip" }, defs);
    el("circle", { cx: 0, cy: 0, r: geo.ball_radius }, clip);

    el("rect", { class: "rail", x: -RAIL, y: -RAIL, width: L + 2 * RAIL, height: W + 2 * RAIL, rx: 0.03 }, g);
    el("rect", { class: "cloth", x: -CUSHION_DEPTH, y: -CUSHION_DEPTH, width: L + 2 * CUSHION_DEPTH, height: W + 2 * CUSHION_DEPTH }, g);
    for (const p of geo.pockets) el("circle", { class: "pocket", cx: p.x, cy: sy(p.y), r: p.r }, g);
    for (const c of geo.cushions) el("polygon", { class: "cushion", points: cushionPolygon(c, geo) }, g);
    for (const j of geo.jaws) el("circle", { class: "jaw", cx: j.x, cy: sy(j.y), r: j.r }, g);
    // sights on the rails, head string and foot spot
    for (let k = 1; k < 8; k++) {
      if (k === 4) continue;
      for (const y of [-RAIL / 2, W + RAIL / 2]) el("circle", { class: "diamond", cx: (k * L) / 8, cy: sy(y), r: 0.006 }, g);
    }
    for (let k = 1; k < 4; k++) {
      for (const x of [-RAIL / 2, L + RAIL / 2]) el("circle", { class: "diamond", cx: x, cy: sy((k * W) / 4), r: 0.006 }, g);
    }
    el("line", { class: "head-string", x1: geo.head_string_x, y1: sy(0), x2: geo.head_string_x, y2: sy(W) }, g);
    el("circle", { class: "spot", cx: geo.foot_spot[0], cy: sy(geo.foot_spot[1]), r: 0.006 }, g);
  }

  // A cushion: the nose segment and its back edge CUSHION_DEPTH behind, the back ends drawn
  // a little towards the pockets (the jaws' facings).
  function cushionPolygon(c, geo) {
    const horizontal = Math.abs(c.y1 - c.y2) < 1e-9;
    const out = horizontal ? (c.y1 < geo.width / 2 ? -1 : 1) : (c.x1 < geo.length / 2 ? -1 : 1);
    const d = CUSHION_DEPTH;
    const flare = 0.35 * d;
    let pts;
    if (horizontal) {
      const y = c.y1, yb = c.y1 + out * d;
      pts = [[c.x1, y], [c.x2, y], [c.x2 + flare, yb], [c.x1 - flare, yb]];
    } else {
      const x = c.x1, xb = c.x1 + out * d;
      pts = [[x, c.y1], [x, c.y2], [xb, c.y2 + flare], [xb, c.y1 - flare]];
    }
    return pts.map(([x, y]) => `${x},${sy(y)}`).join(" ");
  }

  // ---------------------------------------------------------------- balls

  function drawBall(id, x, y) {
    const R = app.geometry.ball_radius;
    const g = el("g", { class: "ball", "data-ball": id, transform: `translate(${x} ${sy(y)})` }, layers.balls);
    const stripe = id >= 9;
    el("circle", { r: R, fill: stripe ? COLOURS[0] : colourOf(id) }, g);
    if (stripe) el("rect", { x: -R, y: -0.55 * R, width: 2 * R, height: 1.1 * R, fill: colourOf(id), "clip-path": "url(#ball-clip)" }, g);
    if (id !== 0) {
      el("circle", { r: 0.5 * R, fill: COLOURS[0] }, g);
      const t = el("text", { class: "ball-number", "font-size": 0.6 * R, y: 0.02 * R }, g);
      t.textContent = String(id);
    }
    el("circle", { class: "ball-shade", r: R }, g);
    return g;
  }

  function drawBalls(balls) {
    clear(layers.balls);
    for (const b of balls) drawBall(b.id, b.x, b.y);
  }

  function renderState(state) {
    app.state = JSON.parse(JSON.stringify(state));
    drawBalls(app.state.balls);
    $("state-json").value = JSON.stringify(app.state, null, 1);
  }

  // Draw the table of a preset (null: the service's default preset).
  async function setPreset(name) {
    if (app.geometry && app.geometry.table === name) return;
    app.geometry = await api("GET", name ? `/v1/geometry?table=${encodeURIComponent(name)}` : "/v1/geometry");
    $("table-preset").value = app.geometry.table;
    drawTable(app.geometry);
  }

  // ---------------------------------------------------------------- actions

  async function loadRack() {
    const seed = Math.max(0, Math.floor(Number($("rack-seed").value) || 0));
    const preset = $("table-preset").value;
    await setPreset(preset);
    const state = await api("GET", `/v1/rack?seed=${seed}&table=${encodeURIComponent(preset)}`);
    clear(layers.paths);
    clear(layers.plan);
    renderState(state);
    setStatus(`rack ${seed} on the ${preset} table`);
    return state;
  }

  async function loadStateFromText() {
    const state = JSON.parse($("state-json").value);
    await setPreset(state.table || $("table-preset").value);
    clear(layers.paths);
    clear(layers.plan);
    renderState(state);
    setStatus("state loaded");
  }

  function strokeFromInputs() {
    return {
      angle: (Number($("stroke-angle").value) * Math.PI) / 180,
      impulse: Number($("stroke-speed").value) * app.geometry.ball_mass,
      side: Number($("stroke-side").value),
      top: Number($("stroke-top").value),
    };
  }

  // Simulate a stroke (default: the one in the form) from the drawn state and animate it.
  // ``plan``: the plan whose chosen stroke this is (its drawing stays); none clears it.
  async function simulateStroke(stroke = strokeFromInputs(), plan = null) {
    const start = JSON.parse(JSON.stringify(app.state));
    const body = { state: { table: start.table, balls: start.balls }, stroke };
    const mine = ++animationId; // a newer plan arriving while this one simulates wins
    const result = await api("POST", "/v1/simulate", body);
    if (mine !== animationId) return null;
    app.lastSimulation = result;
    app.lastPlayed = { start, result, plan };
    $("btn-replay").disabled = false;
    if (!plan) clear(layers.plan);
    drawTrajectory(result.trajectory);
    const pocketed = result.pocketed.map((p) => `${p.ball}→${p.pocket}`).join(", ") || "nothing";
    $("sim-result").textContent =
      `pocketed: ${pocketed}\nfirst contact: ${result.first_contact ?? "none"}` +
      `\n${result.n_events} events, ${fmt(result.duration_s)} s${result.capped ? " (event cap)" : ""}`;
    if (!(await animate(result.trajectory, plan, mine))) return null; // cut by a newer plan
    settle(start, result);
    setStatus("stroke simulated");
    return result;
  }

  // The balls where the stroke left them.
  function settle(start, result) {
    const cueOn = result.final.some((b) => b.id === 0);
    renderState({ ...start, balls: result.final, is_break: false, ball_in_hand: !cueOn });
  }

  // Play the last simulated stroke again from where it started (its plan stays drawn).
  async function replay() {
    const played = app.lastPlayed;
    if (!played) throw new Error("nothing to replay");
    renderState(played.start);
    drawTrajectory(played.result.trajectory);
    const mine = ++animationId;
    if (!(await animate(played.result.trajectory, played.plan, mine))) return null;
    settle(played.start, played.result);
    setStatus("stroke replayed");
    return played.result;
  }

  function drawTrajectory(traj) {
    clear(layers.paths);
    for (const path of traj.balls) {
      const pts = path.points;
      const moved = pts.some((p) => Math.hypot(p[0] - pts[0][0], p[1] - pts[0][1]) > 1e-4);
      if (!moved) continue;
      const d = pts.map((p, k) => `${k ? "L" : "M"}${p[0]} ${sy(p[1])}`).join(" ");
      el("path", { class: "trajectory", "data-ball": path.id, d, stroke: path.id === 0 ? "#ffffff" : colourOf(path.id) }, layers.paths);
    }
  }

  // Move the balls along their sampled paths in real time (at most ``animationS`` of wall clock);
  // resolves true at the end, false when a newer animation (``animationId``) cut it.
  function animate(traj, plan = null, mine = ++animationId) {
    const who = plan && plan.plan_id ? plan.plan_id : null;
    const nodes = new Map();
    for (const g of layers.balls.querySelectorAll("g.ball")) nodes.set(Number(g.dataset.ball), g);
    const total = traj.times.length ? traj.times[traj.times.length - 1] : 0;
    const speedUp = Math.max(app.minSpeedUp, total / app.animationS);
    app.animating = true;
    return new Promise((resolve) => {
      const start = performance.now();
      function frame(now) {
        if (mine !== animationId) { app.cut.push(who); resolve(false); return; }
        // a frame's timestamp may precede `start` (it is the frame's start time): clamp at 0
        const t = Math.max(0, ((now - start) / 1000) * speedUp);
        const k = Math.min(traj.times.length - 1, Math.floor(t / traj.dt));
        for (const path of traj.balls) {
          const g = nodes.get(path.id);
          if (!g) continue;
          if (k >= path.points.length) { g.style.display = "none"; continue; }
          const [x, y] = path.points[k];
          g.setAttribute("transform", `translate(${x} ${sy(y)})`);
        }
        if (t < total) requestAnimationFrame(frame);
        else { app.animating = false; app.completed.push(who); resolve(true); }
      }
      requestAnimationFrame(frame);
    });
  }

  // ---------------------------------------------------------------- plans

  // Ask the service for a plan of the drawn state; a 202 is polled until the plan is done.
  async function requestPlan() {
    const body = {
      table_id: "dashboard",
      state: app.state,
      options: {
        depth: Number($("plan-depth").value),
        time_budget_s: Number($("plan-budget").value),
        seed: Math.max(0, Math.floor(Number($("plan-seed").value) || 0)),
        opponent_mode: $("plan-opponent-mode").value,
        kinematic_mode: $("plan-kinematic-mode").value,
      },
    };
    setStatus("planning…");
    let answer = await api("POST", "/v1/plans", body, true);
    const location = answer.headers.get("Location");
    while (answer.status === 202) {
      await sleep(1000 * Math.min(5, Number(answer.headers.get("Retry-After")) || 1));
      answer = await api("GET", location, undefined, true);
    }
    await showPlan(answer.data);
    return answer.data;
  }

  // Where a plan's strokes start: the cue ball's placement (ball in hand), else where the
  // robot moved it to reach (with repositioning), else null (where it lies).
  const cueSpot = (sg, plan) => sg.cue_ball || (plan && plan.repositioned) || null;

  // Simulate the chosen stroke of the last plan from its state (placing or moving the cue ball first).
  async function playChosen() {
    const plan = app.lastPlan;
    if (!plan) throw new Error("no plan to play");
    const spot = cueSpot(plan, plan);
    const balls = plan.state.balls.filter((b) => !(spot && b.id === 0));
    if (spot) balls.push({ id: 0, x: spot[0], y: spot[1] });
    renderState({ ...plan.state, balls, ball_in_hand: false });
    $("stroke-angle").value = fmt((plan.stroke.angle * 180) / Math.PI, 2);
    $("stroke-speed").value = fmt(plan.stroke.impulse / app.geometry.ball_mass, 2);
    $("stroke-side").value = plan.stroke.side;
    $("stroke-top").value = plan.stroke.top;
    return simulateStroke(plan.stroke, plan); // the exact stroke, not the rounded form values
  }

  // Draw a PlanOut: the state it planned (if given), the chosen stroke's cue line,
  // ghost ball and target pocket, and the ranked suggestions with Q and Ps.
  async function showPlan(plan) {
    if (plan.state) {
      await setPreset(plan.state.table || $("table-preset").value);
      renderState(plan.state);
    }
    app.lastPlan = plan;
    $("btn-play").disabled = !plan.state || plan.kind === "foul";
    clear(layers.paths);
    const suggestions = plan.suggestions && plan.suggestions.length ? plan.suggestions : [plan];
    drawPlan(plan, suggestions.findIndex((sg) => sameStroke(sg, plan)));
    const list = $("suggestions");
    list.replaceChildren();
    suggestions.forEach((sg, i) => {
      const li = document.createElement("li");
      li.dataset.rank = String(i);
      if (sameStroke(sg, plan)) li.classList.add("chosen");
      const target = sg.target_ball == null ? sg.kind || "safety" : `ball ${sg.target_ball} → pocket ${sg.pocket}`;
      li.innerHTML =
        `<span>${target}</span> <span class="num">${fmt((sg.stroke.angle * 180) / Math.PI, 1)}°, ` +
        `${fmt(sg.stroke.impulse / app.geometry.ball_mass, 2)} m/s · Q ${fmt(sg.q, 3)} · Ps ${fmt(sg.ps, 2)}</span>`;
      li.addEventListener("click", () => drawPlan(plan, i));
      list.appendChild(li);
    });
    const st = plan.stats || {};
    const target = plan.target_ball == null ? `a ${plan.kind || "safety"}` : `ball ${plan.target_ball} in pocket ${plan.pocket}`;
    $("plan-summary").textContent =
      `chosen: ${target}, Q ${fmt(plan.q, 3)}, Ps ${fmt(plan.ps, 2)}` +
      (plan.options ? `\ndepth ${plan.options.depth}, ${plan.options.opponent_mode} opponent` : "") +
      (st.nodes != null ? `\n${st.nodes} nodes, ${st.simulations} simulations, ${fmt(st.seconds, 2)} s` : "") +
      (st.depth != null && plan.options && st.depth < plan.options.depth ? ` (budget: depth ${st.depth} done)` : "");
    setStatus(plan.plan_id ? `plan ${plan.plan_id}` : "plan shown");
  }

  const sameStroke = (a, b) => ["angle", "impulse", "side", "top"].every((k) => a.stroke[k] === b.stroke[k]);

  // Draw a plan on its own state: the suggestion ``selected`` (default the chosen one) in
  // full, the others faint; the balls drawn may have moved on (an animation), the drawing
  // stays where the plan was made.
  function drawPlan(plan, selected = 0) {
    const g = layers.plan;
    clear(g);
    const suggestions = plan.suggestions && plan.suggestions.length ? plan.suggestions : [plan];
    const shown = suggestions[Math.max(0, selected)] || plan;
    g.dataset.kind = shown.kind || "";
    g.dataset.selected = String(Math.max(0, selected));
    const balls = plan.state ? plan.state.balls : app.state ? app.state.balls : [];
    const faint = el("g", { class: "runners-up" }, g);
    suggestions.forEach((sg, i) => { if (i !== Math.max(0, selected)) drawSuggestion(sg, plan, balls, faint, true); });
    drawSuggestion(shown, plan, balls, g, false);
  }

  function drawSuggestion(sg, plan, balls, g, faint) {
    const R = app.geometry.ball_radius;
    const ball = (id) => balls.find((b) => b.id === id);
    const spot = cueSpot(sg, plan);
    const cue = spot ? { x: spot[0], y: spot[1] } : ball(0);
    if (!cue) return;
    const dx = Math.cos(sg.stroke.angle), dy = Math.sin(sg.stroke.angle);
    const target = sg.target_ball == null ? null : ball(sg.target_ball);
    const pocket = sg.pocket == null ? null : app.geometry.pockets[sg.pocket];
    if (faint) { // a runner-up: its line to the ghost ball (or along the stroke), and the ghost ball
      const ghost = target ? ghostBall(cue, dx, dy, target, pocket, R) : null;
      const end = ghost || { x: cue.x + dx * 0.6, y: cue.y + dy * 0.6 };
      el("line", { class: "runner-up-line", x1: cue.x, y1: sy(cue.y), x2: end.x, y2: sy(end.y) }, g);
      if (ghost) el("circle", { class: "runner-up-ghost", cx: ghost.x, cy: sy(ghost.y), r: R }, g);
      return;
    }
    if (spot) {
      el("circle", { class: sg.cue_ball ? "cue-placement" : "cue-reposition", cx: cue.x, cy: sy(cue.y), r: 1.6 * R }, g);
      const from = ball(0);
      if (!sg.cue_ball && from) el("line", { class: "cue-move", x1: from.x, y1: sy(from.y), x2: cue.x, y2: sy(cue.y) }, g);
    }
    el("line", { class: "cue-stick", x1: cue.x - dx * 1.5 * R, y1: sy(cue.y - dy * 1.5 * R), x2: cue.x - dx * 0.8, y2: sy(cue.y - dy * 0.8) }, g);
    let end = { x: cue.x + dx * 0.6, y: cue.y + dy * 0.6 };
    if (target) {
      const ghost = ghostBall(cue, dx, dy, target, pocket, R);
      end = ghost;
      el("circle", { class: "ghost-ball", cx: ghost.x, cy: sy(ghost.y), r: R }, g);
      if (pocket) el("line", { class: "aim-line", x1: target.x, y1: sy(target.y), x2: pocket.x, y2: sy(pocket.y) }, g);
    }
    el("line", { class: "cue-line", x1: cue.x, y1: sy(cue.y), x2: end.x, y2: sy(end.y) }, g);
    if (pocket) el("circle", { class: "target-pocket", cx: pocket.x, cy: sy(pocket.y), r: pocket.r + 0.01 }, g);
  }

  // Where the cue ball touches the target on the stroke line (|c + s·d − t| = 2R, first s);
  // if the line misses the ball, the geometric ghost ball behind it on the pocket line.
  function ghostBall(cue, dx, dy, t, pocket, R) {
    const wx = t.x - cue.x, wy = t.y - cue.y;
    const along = wx * dx + wy * dy;
    const disc = along * along - (wx * wx + wy * wy) + 4 * R * R;
    if (disc >= 0 && along > 0) {
      const s = along - Math.sqrt(disc);
      return { x: cue.x + s * dx, y: cue.y + s * dy };
    }
    if (!pocket) return { x: t.x - 2 * R * dx, y: t.y - 2 * R * dy };
    const px = pocket.x - t.x, py = pocket.y - t.y, n = Math.hypot(px, py);
    return { x: t.x - (2 * R * px) / n, y: t.y - (2 * R * py) / n };
  }

  // ---------------------------------------------------------------- following a table

  async function refreshTables() {
    const tables = await api("GET", "/v1/tables");
    const select = $("follow-table");
    const current = select.value;
    // in place: an option kept keeps its element (an operator's open list, a selection in progress)
    const wanted = new Map([["", "—"], ...tables.map((t) => [t.table_id, `${t.table_id} (${t.plans})`])]);
    for (const option of [...select.options]) if (!wanted.has(option.value)) option.remove();
    const have = new Map([...select.options].map((o) => [o.value, o]));
    [...wanted].forEach(([value, text], i) => {
      const option = have.get(value) || new Option(text, value);
      if (option.textContent !== text) option.textContent = text;
      if (select.options[i] !== option) select.insertBefore(option, select.options[i] || null);
    });
    select.value = tables.some((t) => t.table_id === current) ? current : "";
    return tables;
  }

  async function refreshHistory(tableId) {
    const plans = await api("GET", `/v1/tables/${encodeURIComponent(tableId)}/plans?limit=20`);
    const list = $("history");
    list.replaceChildren();
    for (const p of plans) {
      const li = document.createElement("li");
      li.dataset.plan = p.plan_id;
      li.dataset.status = p.status;
      const what = p.status === "done"
        ? `${p.target_ball == null ? p.kind : `ball ${p.target_ball} → ${p.pocket}`} · Q ${fmt(p.q, 3)} · depth ${p.depth}`
        : p.status;
      li.textContent = `${p.created_at.slice(11, 19)} ${p.plan_id.slice(0, 8)} ${what}`;
      if (p.status === "done") li.addEventListener("click", guarded(() => showStoredPlan(p.plan_id)));
      list.appendChild(li);
    }
    return plans;
  }

  // The model the plan used for its opponent (online: learnt from the observations so far),
  // and the opponent's model now, which the next plan uses.
  async function showOpponent(plan) {
    const id = plan.options && plan.options.opponent_id;
    if (!id) {
      $("opponent").textContent = `opponent: the default human model (${plan.options.opponent_mode})`;
      return;
    }
    const model = (m) => `γh ${fmt(m.gamma, 2)}, fp ${fmt(m.fp.slope, 2)}·κh + ${fmt(m.fp.intercept, 2)}` +
      (m.fp.ceiling !== undefined && m.fp.ceiling < 1 ? ` (at most ${fmt(m.fp.ceiling, 2)})` : "");
    const used = plan.opponent_model;
    const o = await api("GET", `/v1/opponents/${encodeURIComponent(id)}`);
    const planned = used
      ? `${used.source} model, ${used.n_observations} observations (${used.n_pots} pots), ${model(used.model)}`
      : `${o.source} model, ${o.n_observations} observations, ${model(o.model)}`;
    const now = used && (o.source !== used.source || o.n_observations !== used.n_observations)
      ? `; now ${o.source}, ${o.n_observations} observations, ${model(o.model)}` : "";
    const weak = (o.weaknesses || []).map((w) => w.summary).join("; ");
    $("opponent").textContent = `opponent ${o.opponent_id}: ${planned}${now}` + (weak ? `; weaknesses: ${weak}` : "");
  }

  // Show a stored plan and its opponent at once, then (``play``) animate the chosen
  // stroke's simulated trajectory; a newer plan shown meanwhile cuts the animation.
  // ``newestOnly``: skip it if a newer plan of the followed table finished while it loaded.
  async function showStoredPlan(planId, { play = true, newestOnly = false } = {}) {
    const plan = await api("GET", `/v1/plans/${planId}`);
    if (newestOnly && planId !== app.newest) return null; // the newer one is being shown
    animationId++; // cut what runs or loads: this plan is newer
    app.animating = false;
    await showPlan(plan);
    app.followed = plan;
    app.shown.push(plan.plan_id);
    await showOpponent(plan);
    setStatus(`plan ${plan.plan_id} (${plan.table_id})`);
    if (play && plan.kind !== "foul") await playChosen();
    return plan;
  }

  // Read a server-sent event stream at ``path`` until ``ctrl`` aborts, reconnecting after a
  // dropped stream; ``onEvent`` gets each event's data (not awaited: a slow handler never
  // holds the stream), ``onState`` "live" or the error.
  async function readEvents(path, ctrl, onEvent, onState) {
    while (!ctrl.signal.aborted) {
      try {
        const headers = { Accept: "text/event-stream" };
        const token = $("api-token").value.trim();
        if (token) headers.Authorization = `Bearer ${token}`;
        const resp = await fetch(path, { headers, signal: ctrl.signal });
        if (!resp.ok) throw new Error(`events: ${resp.status}`);
        onState("live");
        const reader = resp.body.pipeThrough(new TextDecoderStream()).getReader();
        let buffer = "";
        for (;;) {
          const { value, done } = await reader.read();
          if (done) break;
          buffer += value;
          let cut;
          while ((cut = buffer.indexOf("\n\n")) >= 0) {
            const block = buffer.slice(0, cut);
            buffer = buffer.slice(cut + 2);
            const data = block.split("\n").filter((l) => l.startsWith("data: ")).map((l) => l.slice(6)).join("\n");
            if (data) onEvent(JSON.parse(data));
          }
        }
      } catch (err) {
        if (ctrl.signal.aborted) return;
        onState(err);
      }
      await sleep(1000);
    }
  }

  // The table list and its counts, live: refreshed on every table's plan events.
  function watchTables() {
    const ctrl = new AbortController();
    let pending = null;
    readEvents("/v1/events", ctrl, () => {
      if (!pending) pending = sleep(100).then(() => { pending = null; return refreshTables(); }).catch(() => {});
    }, (state) => { if (state === "live") refreshTables().catch(() => {}); });
    return ctrl;
  }

  // Follow a table: its history and latest plan at once, then every plan event as it comes
  // (a finished plan is shown and animated at once, cutting the animation before it).
  // Reconnects after a dropped stream.
  async function follow(tableId) {
    if (app.following) app.following.abort();
    app.following = null;
    if (!tableId) { $("follow-status").textContent = "Not following."; return; }
    const ctrl = new AbortController();
    app.following = ctrl;
    app.events = [];
    const history = await refreshHistory(tableId);
    app.newest = null;
    const latest = history.find((p) => p.status === "done");
    if (latest) await showStoredPlan(latest.plan_id, { play: false });
    readEvents(`/v1/tables/${encodeURIComponent(tableId)}/events`, ctrl, (event) => onPlanEvent(tableId, event),
      (state) => {
        $("follow-status").textContent = state === "live" ? `Following ${tableId} live.`
          : `Stream lost (${state.message || state}); reconnecting…`;
      });
  }

  // One plan event of the followed table: the history again, and a finished plan shown now
  // (the newest wins: a plan finished while an older one loads or animates replaces it).
  function onPlanEvent(tableId, event) {
    app.events.push(event);
    refreshHistory(tableId).catch((err) => setStatus(String(err.message || err), true));
    if (event.event !== "finished" || event.status !== "done") return;
    app.newest = event.plan_id;
    showStoredPlan(event.plan_id, { newestOnly: true }).catch((err) => setStatus(String(err.message || err), true));
  }

  // ---------------------------------------------------------------- wiring

  function guarded(fn) {
    return async () => {
      if (app.animating) return;
      try { await fn(); } catch (err) { setStatus(String(err.message || err), true); }
    };
  }

  const TOKEN_KEY = "robopool.apiToken";
  $("api-token").value = sessionStorage.getItem(TOKEN_KEY) || "";
  $("api-token").addEventListener("change", () => sessionStorage.setItem(TOKEN_KEY, $("api-token").value.trim()));
  $("btn-rack").addEventListener("click", guarded(loadRack));
  $("btn-simulate").addEventListener("click", guarded(simulateStroke));
  $("btn-load-state").addEventListener("click", guarded(loadStateFromText));
  $("btn-plan").addEventListener("click", guarded(requestPlan));
  $("btn-play").addEventListener("click", guarded(playChosen));
  $("btn-replay").addEventListener("click", guarded(replay));
  $("table-preset").addEventListener("change", guarded(loadRack));
  $("btn-tables").addEventListener("click", guarded(refreshTables));
  $("follow-table").addEventListener("change", guarded(() => follow($("follow-table").value)));

  Object.assign(app, { loadRack, simulateStroke, requestPlan, playChosen, replay, renderState, showPlan, follow,
    refreshTables });
  window.robopool = app;
  window.showPlan = showPlan;
  app.ready = guarded(async () => {
    await setPreset(null);
    await loadRack();
    await refreshTables();
    app.tablesWatch = watchTables();
  })();
})();
