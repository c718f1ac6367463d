/*
 * The 3-D view of a design at its initial configuration (GET /designs/{id}/scene):
 * its joint axes, links, base and platform, its characteristic relations (hover or
 * select one to highlight its axes) and its motion, animated along the sampled
 * configurations the numeric core followed.
 *
 * Plain SVG with an orthographic projection, written by hand: a few hundred lines, no
 * dependency, no build step, and enough for the tens of axes a manipulator has. A
 * WebGL library such as three.js would bring a large download, a bundler or a vendored
 * copy, and shading and lighting a diagram of lines does not need; SVG elements also
 * stay in the document, so they can be focused, labelled, styled and tested.
 *
 * Drag to turn the view, shift-drag to pan, the wheel to zoom; with the drawing
 * focused, the arrow keys turn it (with shift: pan), + and - zoom, 0 resets.
 */
(() => {
  "use strict";
  const page = window.manipcat;
  if (!page) return;
  const { api, h } = page;
  const NS = "http://www.w3.org/2000/svg";
  const WIDTH = 640;
  const HEIGHT = 480;
  // legs in the Okabe-Ito colours (told apart with every common colour vision)
  const COLOURS = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#8a6d00", "#444444"];
  const PERIOD_MS = 2400;
  let counter = 0;

  function s(tag, attrs, ...children) {
    const node = document.createElementNS(NS, tag);
    for (const [name, value] of Object.entries(attrs || {})) {
      if (value !== null && value !== undefined && value !== false) node.setAttribute(name, String(value));
    }
    for (const child of children.flat()) if (child) node.append(child);
    return node;
  }
  const colour = (leg) => (leg === null || leg === undefined ? "#555555" : COLOURS[leg % COLOURS.length]);
  const fixed = (x) => (Math.abs(x) < 5e-7 ? "0" : (+x.toFixed(3)).toString());
  const vec = (v) => `(${v.map(fixed).join(", ")})`;

  // --- geometry ----------------------------------------------------------------------

  /** The rotation of the view: turn ``yaw`` about the base z axis, then tilt by ``pitch``. */
  function rotation(view) {
    const cy = Math.cos(view.yaw), sy = Math.sin(view.yaw);
    const cp = Math.cos(view.pitch), sp = Math.sin(view.pitch);
    // rows: screen right, screen up, towards the viewer
    return [
      [cy, -sy, 0],
      [sy * sp, cy * sp, cp],
      [-sy * cp, -cy * cp, sp],
    ];
  }

  function projector(view, fit) {
    const R = rotation(view);
    const k = fit.scale * view.zoom;
    return (p) => {
      const x = p[0] - fit.centre[0], y = p[1] - fit.centre[1], z = p[2] - fit.centre[2];
      return [
        (R[0][0] * x + R[0][1] * y + R[0][2] * z) * k + view.panX,
        -(R[1][0] * x + R[1][1] * y + R[1][2] * z) * k + view.panY,
      ];
    };
  }

  const add = (p, d, t) => [p[0] + t * d[0], p[1] + t * d[1], p[2] + t * d[2]];

  /** Centre and scale that fit every joint point and axis segment in the drawing. */
  function fitting(scene) {
    const half = scene.axis_half_length;
    const pts = [];
    for (const joint of scene.joints) {
      pts.push(joint.point);
      for (const axis of joint.axes) pts.push(add(axis.point, axis.direction, half), add(axis.point, axis.direction, -half));
    }
    const lo = [0, 1, 2].map((i) => Math.min(...pts.map((p) => p[i])));
    const hi = [0, 1, 2].map((i) => Math.max(...pts.map((p) => p[i])));
    const centre = lo.map((v, i) => (v + hi[i]) / 2);
    const radius = Math.max(1e-9, ...pts.map((p) => Math.hypot(p[0] - centre[0], p[1] - centre[1], p[2] - centre[2])));
    return { centre, scale: (0.92 * Math.min(WIDTH, HEIGHT)) / (2 * radius) };
  }

  /** The geometry at the start: what every frame replaces. */
  function initialPose(scene) {
    return {
      axes: scene.joints.flatMap((j) => j.axes.map((a) => [...a.point, ...a.direction])),
      points: scene.joints.map((j) => j.point),
      links: scene.links.map((l) => l.points),
    };
  }

  const mix = (a, b, t) => a.map((x, i) => x + t * (b[i] - x));

  /** The pose at a fractional frame index, between its two neighbouring frames. */
  function poseAt(mode, index) {
    const lo = Math.max(0, Math.min(mode.frames.length - 1, Math.floor(index)));
    const hi = Math.min(mode.frames.length - 1, lo + 1);
    const t = Math.max(0, Math.min(1, index - lo));
    const a = mode.frames[lo], b = mode.frames[hi];
    return {
      axes: a.axes.map((v, i) => mix(v, b.axes[i], t)),
      points: a.points.map((v, i) => mix(v, b.points[i], t)),
      links: a.links.map((l, i) => l.map((v, k) => mix(v, b.links[i][k], t))),
    };
  }

  // --- the drawing -------------------------------------------------------------------

  function build(scene, record) {
    const id = `v3d-${++counter}`;
    const fit = fitting(scene);
    const view = { yaw: -0.6, pitch: 0.42, zoom: 1, panX: 0, panY: 0, labels: scene.joints.length <= 24 };
    const initial = initialPose(scene);
    let pose = initial;
    const half = scene.axis_half_length;
    const axisList = scene.joints.flatMap((j) => j.axes.map((a) => ({ ...a, joint: j })));
    const jointIndex = new Map(scene.joints.map((j, i) => [j.id, i]));

    const arrow = s("marker", { id: `${id}-arrow`, viewBox: "0 0 10 10", refX: "9", refY: "5", markerWidth: "4.5", markerHeight: "4.5", orient: "auto-start-reverse", markerUnits: "strokeWidth" },
      s("path", { d: "M0,0 L10,5 L0,10 z", fill: "context-stroke" }));
    const linksLayer = s("g", { class: "v3d-links" });
    const axesLayer = s("g", { class: "v3d-axes" });
    const marksLayer = s("g", { class: "v3d-marks" });
    const labelsLayer = s("g", { class: "v3d-labels", "aria-hidden": "true" });
    const svg = s("svg", {
      class: "v3d-svg", viewBox: `${-WIDTH / 2} ${-HEIGHT / 2} ${WIDTH} ${HEIGHT}`, role: "img", tabindex: "0",
      "aria-label": `3-D view of ${scene.name}: ${axisList.length} joint axes; drag or use the arrow keys to turn, shift to pan, + and - to zoom, 0 to reset`,
      "data-axes": axisList.filter((a) => a.joint.type !== "S").length,
    }, s("defs", {}, arrow), linksLayer, axesLayer, marksLayer, labelsLayer);

    const linkShapes = scene.links.map((link) => {
      const cls = link.role === "base" ? "v3d-link v3d-base" : link.role === "ee" ? "v3d-link v3d-platform" : "v3d-link";
      const shape = s(link.closed ? "polygon" : "polyline", {
        class: cls, "data-link": link.id, stroke: link.role === "link" ? colour(link.leg) : null,
      }, s("title", {}, `${link.role === "base" ? "base" : link.role === "ee" ? "end-effector" : "link"} ${link.id}`));
      linksLayer.append(shape);
      return shape;
    });
    const axisShapes = axisList.map((axis) => {
      const stroke = colour(axis.joint.leg);
      const g = s("g", { class: `v3d-axis v3d-${axis.kind}${axis.actuated ? " v3d-actuated" : ""}`, "data-axis": axis.id, "data-joint": axis.joint.id });
      g.append(s("title", {}, `${axis.id}: ${axis.kind === "P" ? "prismatic" : axis.kind === "H" ? "helical" : "revolute"} axis of the ${axis.joint.type} joint ${axis.joint.id}${axis.actuated ? ", actuated" : ""}; direction ${vec(axis.direction)}${axis.located ? `, through ${vec(axis.point)} m` : ""}`));
      if (axis.joint.type === "S") { g.classList.add("v3d-spherical"); axesLayer.append(g); return { g }; }
      const line = s("line", { class: "axis-line", stroke, "marker-end": axis.kind === "P" ? `url(#${id}-arrow)` : null });
      g.append(line);
      const dot = axis.kind === "P" ? null : s("circle", { class: "v3d-point", r: "3.2", stroke });
      if (dot) g.append(dot);
      axesLayer.append(g);
      return { g, line, dot };
    });
    const marks = scene.joints.map((joint) => {
      if (joint.type !== "U" && joint.type !== "S") return null;
      const mark = joint.type === "S"
        ? s("circle", { class: "v3d-centre v3d-S", r: "6", stroke: colour(joint.leg), "data-joint": joint.id }, s("title", {}, `centre of the spherical joint ${joint.id}, ${vec(joint.centre)} m`))
        : s("rect", { class: "v3d-centre v3d-U", width: "8", height: "8", stroke: colour(joint.leg), "data-joint": joint.id }, s("title", {}, `centre of the universal joint ${joint.id}, ${vec(joint.centre)} m`));
      marksLayer.append(mark);
      return mark;
    });
    const labels = scene.joints.map((joint) => {
      const text = s("text", { class: "v3d-label" });
      text.textContent = joint.id;
      labelsLayer.append(text);
      return text;
    });

    function draw() {
      const P = projector(view, fit);
      const pt = (p) => P(p).map((c) => c.toFixed(2));
      scene.links.forEach((link, i) => {
        linkShapes[i].setAttribute("points", pose.links[i].map((p) => pt(p).join(",")).join(" "));
      });
      axisList.forEach((axis, i) => {
        const shape = axisShapes[i];
        if (!shape.line) return;
        const v = pose.axes[i];
        const p = v.slice(0, 3), d = v.slice(3);
        const [x1, y1] = pt(axis.kind === "P" ? add(p, d, -half * 0.6) : add(p, d, -half));
        const [x2, y2] = pt(axis.kind === "P" ? add(p, d, half * 0.6) : add(p, d, half));
        shape.line.setAttribute("x1", x1); shape.line.setAttribute("y1", y1);
        shape.line.setAttribute("x2", x2); shape.line.setAttribute("y2", y2);
        if (shape.dot) { const [cx, cy] = pt(p); shape.dot.setAttribute("cx", cx); shape.dot.setAttribute("cy", cy); }
      });
      scene.joints.forEach((joint, i) => {
        const [x, y] = P(pose.points[i]);
        const mark = marks[i];
        if (mark && mark.tagName === "circle") { mark.setAttribute("cx", x.toFixed(2)); mark.setAttribute("cy", y.toFixed(2)); }
        else if (mark) { mark.setAttribute("x", (x - 4).toFixed(2)); mark.setAttribute("y", (y - 4).toFixed(2)); }
        labels[i].setAttribute("x", (x + 6).toFixed(2));
        labels[i].setAttribute("y", (y - 6).toFixed(2));
      });
      labelsLayer.style.display = view.labels ? "" : "none";
    }

    // --- turning, panning, zooming -------------------------------------------------
    const reset = () => Object.assign(view, { yaw: -0.6, pitch: 0.42, zoom: 1, panX: 0, panY: 0 });
    const limitPitch = () => { view.pitch = Math.max(-Math.PI / 2, Math.min(Math.PI / 2, view.pitch)); };
    const zoomBy = (f) => { view.zoom = Math.max(0.2, Math.min(20, view.zoom * f)); };
    let drag = null;
    svg.addEventListener("pointerdown", (event) => {
      if (event.button !== 0) return;
      drag = { x: event.clientX, y: event.clientY, pan: event.shiftKey };
      svg.setPointerCapture(event.pointerId);
      svg.classList.add("v3d-dragging");
    });
    svg.addEventListener("pointermove", (event) => {
      if (!drag) return;
      const rect = svg.getBoundingClientRect();
      const unit = WIDTH / Math.max(1, rect.width);   // screen pixels to drawing units
      const dx = event.clientX - drag.x, dy = event.clientY - drag.y;
      drag.x = event.clientX; drag.y = event.clientY;
      if (drag.pan || event.shiftKey) { view.panX += dx * unit; view.panY += dy * unit; }
      else { view.yaw += dx * 0.01; view.pitch += dy * 0.01; limitPitch(); }
      draw();
    });
    const endDrag = () => { drag = null; svg.classList.remove("v3d-dragging"); };
    svg.addEventListener("pointerup", endDrag);
    svg.addEventListener("pointercancel", endDrag);
    svg.addEventListener("wheel", (event) => {
      event.preventDefault();
      zoomBy(Math.exp(-event.deltaY * 0.0015));
      draw();
    }, { passive: false });
    svg.addEventListener("keydown", (event) => {
      const step = 0.08, pan = 12;
      const keys = {
        ArrowLeft: () => (event.shiftKey ? (view.panX -= pan) : (view.yaw -= step)),
        ArrowRight: () => (event.shiftKey ? (view.panX += pan) : (view.yaw += step)),
        ArrowUp: () => (event.shiftKey ? (view.panY -= pan) : ((view.pitch -= step), limitPitch())),
        ArrowDown: () => (event.shiftKey ? (view.panY += pan) : ((view.pitch += step), limitPitch())),
        "+": () => zoomBy(1.15), "=": () => zoomBy(1.15), "-": () => zoomBy(1 / 1.15), "0": reset,
      };
      const act = keys[event.key];
      if (!act) return;
      event.preventDefault();
      act();
      draw();
    });

    // --- the relations ---------------------------------------------------------------
    let selected = null;
    function highlight(relation) {
      const axes = new Set(relation ? relation.axes : []);
      const joints = new Set(relation ? relation.joints : []);
      svg.classList.toggle("v3d-highlighting", !!relation);
      axisShapes.forEach((shape, i) => shape.g.classList.toggle("hl", axes.has(axisList[i].id)));
      marks.forEach((mark, i) => {
        if (mark) mark.classList.toggle("hl", scene.joints[i].type === "S" && joints.has(scene.joints[i].id));
      });
    }
    const describe = (r) => `${r.kind === "set" ? `${r.relation} set` : r.relation}: ${r.elements.join(r.kind === "pair" ? " – " : ", ")}`;
    const relationButtons = scene.relations.map((relation, n) => {
      const button = h("button", { type: "button", class: "v3d-relation", "aria-pressed": "false", "data-relation": n },
        h("span", {}, relation.kind === "set" ? `${relation.relation} set` : relation.relation), " ",
        h("span", { class: "mono" }, relation.elements.join(relation.kind === "pair" ? " – " : ", ")),
        relation.declared ? h("span", { class: "hint" }, " (declared)") : null);
      button.addEventListener("mouseenter", () => highlight(relation));
      button.addEventListener("focus", () => highlight(relation));
      button.addEventListener("mouseleave", () => highlight(selected));
      button.addEventListener("blur", () => highlight(selected));
      button.addEventListener("click", () => {
        selected = selected === relation ? null : relation;
        relationButtons.forEach((b, k) => b.setAttribute("aria-pressed", String(scene.relations[k] === selected)));
        highlight(selected);
        status.textContent = selected ? `Highlighted: ${describe(selected)} (${selected.axes.length} axes).` : "No relation highlighted.";
      });
      return button;
    });
    const status = h("p", { class: "hint v3d-status", "aria-live": "polite" });

    // --- the motion ------------------------------------------------------------------
    const modes = scene.motion.modes.filter((m) => m.frames.length > 1);
    let frameRequest = null;
    let startTime = 0;
    const modeSelect = modes.length > 1 ? h("select", { id: `${id}-mode`, class: "v3d-mode" },
      modes.map((m, k) => h("option", { value: k }, m.label))) : null;
    const animate = h("button", { type: "button", class: "v3d-animate", "aria-pressed": "false", disabled: !modes.length },
      "Animate the motion");
    const motionNote = h("p", { class: "hint v3d-motion-note" });
    const currentMode = () => modes[modeSelect ? +modeSelect.value : 0];
    function describeMode() {
      const m = currentMode();
      if (!m) { motionNote.textContent = "No motion to show: the design does not move at its initial configuration."; return; }
      const ee = m.ee_twist ? ` End-effector at the start: v = ${vec(m.ee_twist.v)}, ω = ${vec(m.ee_twist.w)} rad per metre of the fastest point's travel.` : "";
      motionNote.textContent = `${m.label}${m.finite ? "" : " (followed only part of the way: a singularity or the edge of the workspace is near)"}.${ee}`;
    }
    function tick(now) {
      const m = currentMode();
      const phase = Math.sin((2 * Math.PI * (now - startTime)) / PERIOD_MS);
      const before = m.start, after = m.frames.length - 1 - m.start;
      const index = m.start + (phase < 0 ? phase * before : phase * after);
      pose = poseAt(m, index);
      draw();
      frameRequest = requestAnimationFrame(tick);
    }
    function stop() {
      if (frameRequest !== null) cancelAnimationFrame(frameRequest);
      frameRequest = null;
      animate.setAttribute("aria-pressed", "false");
      svg.dataset.animating = "false";
      pose = initial;
      if (svg.isConnected) draw();
    }
    animate.addEventListener("click", () => {
      if (frameRequest !== null) { stop(); return; }
      if (!svg.isConnected || !currentMode()) return;
      animate.setAttribute("aria-pressed", "true");
      svg.dataset.animating = "true";
      startTime = performance.now();
      frameRequest = requestAnimationFrame(tick);
    });
    if (modeSelect) modeSelect.addEventListener("change", describeMode);
    // a drawing taken out of the page stops its animation
    const watch = () => { if (frameRequest !== null && !svg.isConnected) stop(); else if (frameRequest !== null) setTimeout(watch, 500); };
    animate.addEventListener("click", () => setTimeout(watch, 500));

    const labelsButton = h("button", { type: "button", class: "v3d-labels-toggle", "aria-pressed": String(view.labels) }, "Joint labels");
    labelsButton.addEventListener("click", () => {
      view.labels = !view.labels;
      labelsButton.setAttribute("aria-pressed", String(view.labels));
      draw();
    });
    const resetButton = h("button", { type: "button" }, "Reset the view");
    resetButton.addEventListener("click", () => { reset(); draw(); });

    const legend = h("ul", { class: "v3d-legend" },
      scene.legs.map((leg, n) => h("li", {}, h("span", { class: "v3d-swatch", style: `background:${colour(n)}` }), `leg ${leg.label}`)),
      h("li", {}, h("span", { class: "v3d-swatch v3d-swatch-base" }), "base"),
      scene.end_effector ? h("li", {}, h("span", { class: "v3d-swatch v3d-swatch-platform" }), "end-effector") : null,
      h("li", { class: "hint" }, "R: line with its point · P: arrow · U: square · S: circle · actuated: thick"));

    draw();
    describeMode();
    const modePicker = modeSelect ? h("label", { for: modeSelect.id }, "Mode ") : null;
    return h("div", { class: "v3d" },
      h("div", { class: "v3d-frame" }, svg),
      legend,
      h("div", { class: "v3d-controls" }, animate, modePicker, modeSelect, labelsButton, resetButton),
      motionNote,
      h("p", { class: "hint" }, `${axisList.length} elementary axes in metres, base frame. Drag to turn, shift-drag to pan, the wheel to zoom; with the drawing focused: arrow keys, + and -, 0 to reset.`),
      scene.relations.length
        ? h("details", { class: "v3d-relations", open: true },
          h("summary", {}, `Characteristic relations (${scene.relations.length}): hover or select one to highlight its axes`),
          h("ul", { class: "v3d-relation-list" }, relationButtons.map((b) => h("li", {}, b))), status)
        : h("p", { class: "hint" }, "No characteristic relations."),
      h("p", { class: "hint" }, h("a", { href: `#view3d=${encodeURIComponent(`id=${record.id}`)}` }, "Open the 3-D view alone")));
  }

  // --- where it is shown -------------------------------------------------------------

  function viewPart(record) {
    const part = h("div", { class: "detail-part v3d-part" }, h("h4", {}, "3-D view at the initial configuration"));
    if (record.analysis && record.analysis.geometry === false) {
      part.append(h("p", { class: "hint" }, "This design has no geometry: there is nothing to draw in 3-D."));
      return part;
    }
    const holder = h("div", { "aria-busy": "true" }, h("p", { class: "status" }, "Drawing the axes…"));
    part.append(holder);
    api(`/designs/${encodeURIComponent(record.id)}/scene`).then(({ data }) => {
      holder.replaceChildren(build(data, record));
      holder.setAttribute("aria-busy", "false");
    }, (error) => {
      holder.replaceChildren(page.problemBox(error, "The 3-D view could not be drawn"));
      holder.setAttribute("aria-busy", "false");
    });
    return part;
  }

  page.detailParts.push(viewPart);
  // #view3d=id=... : the design's details, scrolled to its 3-D view
  page.views.view3d = async (params, { focus = true } = {}) => {
    const id = params.get("id");
    if (!id) return;
    await page.openDesign(id, { focus: false });
    const part = document.querySelector("#detail .v3d-part");
    if (part) {
      part.scrollIntoView({ block: "start" });
      const wait = () => {
        const svg = part.querySelector("svg.v3d-svg");
        if (svg) { if (focus) svg.focus({ preventScroll: true }); }
        else if (part.isConnected) setTimeout(wait, 100);
      };
      wait();
    }
  };
  page.route();
})();
