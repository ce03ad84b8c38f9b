// The tablet page of sharewalk (ACANTO, thesis §1): the map, the places as large
// buttons, the walker live. Everything comes from this server: no external network.
"use strict";
(function () {
  const SVG = "http://www.w3.org/2000/svg";
  const LABEL_PX = 22;          // place labels on the map: at least this tall on screen
  const TRAIL_POINTS = 2000;    // the trail keeps this many points
  const EVENTS_SHOWN = 6;
  const PING_MS = 4000;         // a ping this often: an idle server sends nothing otherwise
  const STALE_MS = 10000;       // no message for this long: the connection is dead (half-open)
  const token = new URLSearchParams(window.location.search).get("token");
  const $ = (id) => document.getElementById(id);
  const view = { map: null, bounds: null, trail: [], socket: null, retry: 500, chosen: null, states: 0,
                 connected: false, lastMessage: 0, refused: false };
  // figures the tests and the benchmark read: states received, their latency [s]
  window.sharewalk = { states: 0, latencies: [], phase: "connecting", last: null, connected: false };

  function el(tag, attrs, parent) {
    const node = document.createElementNS(SVG, tag);
    for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, String(v));
    if (parent) parent.appendChild(node);
    return node;
  }
  // map metres -> SVG user units (y up becomes y down)
  function X(x) { return x - view.bounds[0]; }
  function Y(y) { return view.bounds[3] - y; }
  function points(list) { return list.map((p) => X(p[0]).toFixed(3) + "," + Y(p[1]).toFixed(3)).join(" "); }

  function drawMap(map) {
    view.map = map;
    const pad = 0.3;
    const b = map.bounds;
    view.bounds = [b[0] - pad, b[1] - pad, b[2] + pad, b[3] + pad];
    const svg = $("map");
    svg.setAttribute("viewBox", "0 0 " + (view.bounds[2] - view.bounds[0]).toFixed(3) + " " +
                     (view.bounds[3] - view.bounds[1]).toFixed(3));
    const g = $("map-static");
    g.replaceChildren();
    if (map.boundary) el("polygon", { class: "boundary", points: points(map.boundary) }, g);
    for (const ob of map.obstacles) {
      const poly = el("polygon", { class: "obstacle", points: points(ob.polygon) }, g);
      el("title", {}, poly).textContent = ob.name.replace(/_/g, " ");
    }
    const buttons = $("places");
    buttons.replaceChildren();
    for (const place of map.places) {
      el("circle", { class: "place-dot", r: 0.22, cx: X(place.x), cy: Y(place.y), "data-place": place.name }, g);
      // the label on the side with more room (a place near the east wall: to its left)
      const east = place.x > (b[0] + b[2]) / 2;
      const label = el("text", { class: "place-label", x: X(place.x) + (east ? -0.3 : 0.3), y: Y(place.y) + 0.18,
                                 "text-anchor": east ? "end" : "start", "data-place": place.name,
                                 "data-east": String(east) }, g);
      label.textContent = place.label;
      const button = document.createElement("button");
      button.type = "button";
      button.className = "place";
      button.dataset.place = place.name;
      button.textContent = place.label;
      button.setAttribute("aria-pressed", "false");
      button.disabled = !view.connected;
      button.addEventListener("click", () => go(place.name));
      buttons.appendChild(button);
    }
    scaleLabels();
  }

  function scaleLabels() {
    if (!view.bounds) return;
    const svg = $("map");
    const box = svg.getBoundingClientRect();
    const w = view.bounds[2] - view.bounds[0], h = view.bounds[3] - view.bounds[1];
    const pxPerMetre = Math.min(box.width / w, box.height / h) || 1;
    const size = Math.max(0.4, LABEL_PX / pxPerMetre);
    const placed = [];
    for (const label of document.querySelectorAll(".place-label")) {
      label.style.fontSize = size.toFixed(3) + "px";
      label.style.strokeWidth = (size * 0.2).toFixed(3) + "px";
      // the first of: its side, the other side, below, above that overlaps no label placed before
      const dot = view.map.places.find((p) => p.name === label.dataset.place);
      const px = X(dot.x), py = Y(dot.y);
      const east = label.getAttribute("data-east") === "true";
      const spots = [[east ? "end" : "start", px + (east ? -0.3 : 0.3), py + 0.18],
                     [east ? "start" : "end", px + (east ? 0.3 : -0.3), py + 0.18],
                     ["middle", px, py + 0.3 + size * 0.8], ["middle", px, py - 0.35]];
      let box = null;
      for (const [anchor, x, y] of spots) {
        label.setAttribute("text-anchor", anchor);
        label.setAttribute("x", x.toFixed(3));
        label.setAttribute("y", y.toFixed(3));
        box = label.getBBox();
        const hit = placed.some((o) => box.x < o.x + o.width && o.x < box.x + box.width &&
                                       box.y < o.y + o.height && o.y < box.y + box.height);
        const inside = box.x >= 0 && box.x + box.width <= w && box.y >= 0 && box.y + box.height <= h;
        if (!hit && inside) break;
      }
      if (box) placed.push(box);
    }
  }

  function drawPath(path) {
    $("path").setAttribute("points", path && path.polyline ? points(path.polyline) : "");
    view.chosen = path ? path.place : null;
    for (const b of document.querySelectorAll(".place")) {
      b.setAttribute("aria-pressed", String(b.dataset.place === view.chosen));
    }
    for (const d of document.querySelectorAll(".place-dot")) {
      d.classList.toggle("chosen", d.dataset.place === view.chosen);
    }
    view.trail = [];
  }

  function drawWalker(s) {
    const x = X(s.x), y = Y(s.y), th = -s.theta;  // y down: angles turn the other way
    const body = $("walker-body");
    body.setAttribute("cx", x.toFixed(3));
    body.setAttribute("cy", y.toFixed(3));
    const c = Math.cos(th), si = Math.sin(th);
    const tip = [x + 0.55 * c, y + 0.55 * si];
    const l = [x + 0.2 * -si, y + 0.2 * c], r = [x - 0.2 * -si, y - 0.2 * c];
    $("walker-nose").setAttribute("points", [tip, l, r].map((p) => p[0].toFixed(3) + "," + p[1].toFixed(3)).join(" "));
    const walker = $("walker");
    walker.classList.toggle("robot", s.authority === "robot");
    walker.classList.toggle("brake", s.brake !== 0);
    walker.dataset.x = s.x.toFixed(3);
    walker.dataset.y = s.y.toFixed(3);
  }

  const SIDE = { "1": "Left", "-1": "Right", "0": "Off" };
  function showState(s, live) {
    window.sharewalk.states += 1;
    window.sharewalk.last = s;
    if (live && typeof s.wall_time === "number") {
      const lat = Date.now() / 1000 - s.wall_time;
      const list = window.sharewalk.latencies;
      list.push(lat);
      if (list.length > 5000) list.splice(0, list.length - 5000);
    }
    drawWalker(s);
    if (s.phase === "guiding") {
      view.trail.push([s.x, s.y]);
      if (view.trail.length > TRAIL_POINTS) view.trail.splice(0, view.trail.length - TRAIL_POINTS);
      $("trail").setAttribute("points", points(view.trail));
    }
    $("authority").textContent = s.authority === "robot" ? "The walker" : "You";
    $("brake").textContent = SIDE[String(s.brake)] || "Off";
    $("bracelet").textContent = SIDE[String(s.bracelet)] || "Off";
    $("remaining").textContent = s.remaining_m === null || s.remaining_m === undefined
      ? "\u2014" : (s.remaining_m < 1 ? "less than 1 metre" : Math.round(s.remaining_m) + " metres");
    setPhase(s.phase);
  }

  function setPhase(phase) {
    document.body.dataset.phase = phase;
    window.sharewalk.phase = phase;
  }

  function announce(text, level) {
    const box = $("announce");
    box.textContent = text;
    box.className = "announce" + (level === "success" || level === "error" ? " " + level : "");
    box.dataset.level = level || "info";
  }

  function addEvent(text) {
    const list = $("events");
    const item = document.createElement("li");
    item.textContent = text;
    list.prepend(item);
    while (list.children.length > EVENTS_SHOWN) list.lastElementChild.remove();
  }

  function handle(msg) {
    switch (msg.type) {
      case "hello":
        drawMap(msg.map);
        drawPath(msg.path);
        showState(msg.state, false);
        break;
      case "state": showState(msg, true); break;
      case "path": drawPath(msg); break;
      case "announce": announce(msg.text, msg.level); addEvent(msg.text); break;
      case "event": addEvent(msg.text); break;
      case "ack": if (!msg.ok && msg.text) announce(msg.text, "error"); break;
      case "error": announce("The walker did not understand: " + msg.message, "error"); break;
      case "pong": break;
      default: break;
    }
  }

  // connected: live updates; not: the status is greyed (stale) and the places disabled
  function setConnected(on, text) {
    view.connected = on;
    window.sharewalk.connected = on;
    document.body.dataset.connected = String(on);
    $("connection").textContent = text;
    for (const b of document.querySelectorAll(".place")) b.disabled = !on;
  }

  function live() {
    return view.connected && view.socket && view.socket.readyState === WebSocket.OPEN &&
      Date.now() - view.lastMessage < STALE_MS;
  }

  function send(obj) {
    if (live()) {
      view.socket.send(JSON.stringify(obj));
      return true;
    }
    announce("Not connected to the walker yet. Please wait a moment.", "error");
    return false;
  }
  function go(place) {
    const label = (view.map.places.find((p) => p.name === place) || { label: place }).label;
    if (send({ type: "go", place: place })) announce("Finding the way to " + label + "\u2026", "info");
  }

  // Stop over the WebSocket when it is live, else over plain HTTP (POST /api/command)
  function stop() {
    if (live()) { view.socket.send(JSON.stringify({ type: "stop" })); return; }
    const headers = { "Content-Type": "application/json" };
    if (token) headers["X-Sharewalk-Token"] = token;
    window.sharewalk.stopPosts = (window.sharewalk.stopPosts || 0) + 1;
    fetch("/api/command", { method: "POST", headers: headers, body: JSON.stringify({ type: "stop" }),
                            cache: "no-store" })
      .then((r) => r.json().then((msg) => {
        if (r.ok && msg.ok) announce(msg.text || "Stopped. The walker is released.", "info");
        else announce("The walker did not stop: " + (msg.message || msg.text || r.status), "error");
      }))
      .catch(() => announce("The walker cannot be reached: press its own stop button.", "error"));
  }

  function refused(reason) {
    view.refused = true;
    const wrong = /token/i.test(reason || "");
    setConnected(false, wrong ? "Wrong token: open the address with the walker's token"
                              : "Refused by the walker: " + (reason || "not allowed"));
    setPhase("refused");
  }

  function connect() {
    if (view.refused) return;
    const scheme = window.location.protocol === "https:" ? "wss://" : "ws://";
    const url = scheme + window.location.host + "/ws" + (token ? "?token=" + encodeURIComponent(token) : "");
    const socket = new WebSocket(url);
    view.socket = socket;
    socket.addEventListener("open", () => {
      if (view.socket !== socket) return;
      view.retry = 500;
      view.lastMessage = Date.now();
      setConnected(true, "Connected to the walker");
    });
    socket.addEventListener("message", (ev) => {
      if (view.socket !== socket) return;
      view.lastMessage = Date.now();
      if (!view.connected) setConnected(true, "Connected to the walker");
      try { handle(JSON.parse(ev.data)); } catch (err) { console.error(err); }
    });
    socket.addEventListener("close", (ev) => {
      if (view.socket !== socket) return;  // (a stale socket already replaced)
      view.socket = null;
      if (ev.code === 1008) { refused(ev.reason); return; }
      lost("Not connected: trying again\u2026");
    });
  }

  function lost(text) {
    setConnected(false, text);
    setPhase("connecting");
    window.setTimeout(connect, view.retry);
    view.retry = Math.min(view.retry * 2, 5000);
  }

  // a ping keeps an idle connection talking; silence past STALE_MS means it is dead
  function watch() {
    const socket = view.socket;
    if (!socket || socket.readyState !== WebSocket.OPEN) return;
    if (Date.now() - view.lastMessage > STALE_MS) {
      view.socket = null;  // its close event (which may come late) is ignored
      try { socket.close(); } catch (err) { /* already closing */ }
      lost("Connection lost: trying again\u2026");
      return;
    }
    socket.send(JSON.stringify({ type: "ping", id: Date.now() }));
  }

  window.addEventListener("DOMContentLoaded", () => {
    $("stop").addEventListener("click", stop);
    window.addEventListener("resize", scaleLabels);
    setConnected(false, "Connecting to the walker\u2026");
    window.setInterval(watch, PING_MS);
    connect();
  });
})();
