// The tablet page of sharewalk (ACANTO, thesis §1): the map, the places as large
// buttons, the walker live. Everything comes from this server: no external network.
"use strict";
(function () {
  const SVG = "http://www.w3.org/2000/svg";
  const LABEL_PX = 22;          // place labels on the map: at least this tall on screen
  const TRAIL_POINTS = 2000;    // the trail keeps this many points
  const EVENTS_SHOWN = 6;
  const token = new URLSearchParams(window.location.search).get("token");
  const $ = (id) => document.getElementById(id);
  const view = { map: null, bounds: null, trail: [], socket: null, retry: 500, chosen: null, states: 0 };
  // figures the tests and the benchmark read: states received, their latency [s]
  window.sharewalk = { states: 0, latencies: [], phase: "connecting", last: null };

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
      default: break;
    }
  }

  function send(obj) {
    if (view.socket && view.socket.readyState === WebSocket.OPEN) {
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
  function stop() { send({ type: "stop" }); }

  function connect() {
    const scheme = window.location.protocol === "https:" ? "wss://" : "ws://";
    const url = scheme + window.location.host + "/ws" + (token ? "?token=" + encodeURIComponent(token) : "");
    const socket = new WebSocket(url);
    view.socket = socket;
    socket.addEventListener("open", () => {
      view.retry = 500;
      $("connection").textContent = "Connected to the walker";
    });
    socket.addEventListener("message", (ev) => {
      try { handle(JSON.parse(ev.data)); } catch (err) { console.error(err); }
    });
    socket.addEventListener("close", () => {
      $("connection").textContent = "Not connected: trying again\u2026";
      setPhase("connecting");
      window.setTimeout(connect, view.retry);
      view.retry = Math.min(view.retry * 2, 5000);
    });
  }

  window.addEventListener("DOMContentLoaded", () => {
    $("stop").addEventListener("click", stop);
    window.addEventListener("resize", scaleLabels);
    connect();
  });
})();
