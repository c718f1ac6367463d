/*
 * The page's Compare view (#compare=a=ID&b=ID): two designs side by side (POST
 * /compare), with the levels at which they are equal, the joint mapping, the
 * differences in the field's words and the similarity; both composition diagrams and
 * both 3-D views (view3d.js), where a joint and its image share a colour. The second
 * design may also be a pasted document (compared, not drawn: it has no stored
 * diagram or scene). A design's details get a "Compare with…" part.
 */
(() => {
  "use strict";
  const page = window.manipcat;
  if (!page) return;
  const { api, h, fill, plural, problemBox, designLink, notation } = page;
  const $ = (selector, root = document) => root.querySelector(selector);
  const enc = encodeURIComponent;
  const SVG_TYPE = "image/svg+xml";

  const LEVELS = [
    ["composition", "Composition", "links and joints, with the actuation"],
    ["composition_unactuated", "Composition, actuation ignored", "links and joints"],
    ["topology", "Topology", "with the relations of the axes"],
    ["geometry_up_to_scale", "Geometry up to scale", "the axes congruent after a scaling"],
    ["geometry", "Geometry", "the axes congruent by a rigid motion"],
  ];
  const METHODS = { ged: "graph edit distance", "ged-bounded": "a bound on the graph edit distance" };

  /** The view of the 3-D renderer (view3d.js) that draws a stored design into an element. */
  function view3dPart() {
    if (page.view3d && typeof page.view3d.part === "function") return page.view3d.part;
    return page.detailParts.find((part) => part.name === "viewPart") || null;
  }

  /** n colours told apart: hues spread by the golden angle, two lightnesses. */
  function palette(n) {
    return Array.from({ length: n }, (_, i) => `hsl(${Math.round((i * 137.508 + 210) % 360)} 78% ${i % 2 ? 34 : 42}%)`);
  }

  // --- the designs to pick from --------------------------------------------------------

  let designList = null;
  /** Every stored design's id and name (first 5000), for the pickers' suggestions. */
  function designs() {
    if (!designList) {
      designList = (async () => {
        const found = [];
        let cursor = null;
        do {
          const params = new URLSearchParams({ limit: "1000" });
          if (cursor) params.set("cursor", cursor);
          const { data } = await api(`/designs?${params}`);
          found.push(...data.items);
          cursor = data.next_cursor;
        } while (cursor && found.length < 5000);
        return found;
      })();
      designList.catch(() => { designList = null; });
    }
    return designList;
  }

  async function fillSuggestions() {
    try {
      const list = await designs();
      $("#compare-designs").replaceChildren(...list.map((d) => h("option", { value: d.id, label: `${d.name} (${d.notation})` })));
    } catch (error) { /* the pickers still take ids */ }
  }

  /** The id a picker's text names: an id, or a design's exact name. */
  async function resolveId(text) {
    const value = text.trim();
    if (!value) return null;
    let list = [];
    try { list = await designs(); } catch (error) { return value; }
    if (list.some((d) => d.id === value)) return value;
    const named = list.filter((d) => d.name.toLowerCase() === value.toLowerCase());
    return named.length === 1 ? named[0].id : value;
  }

  function compareHash(a, b) { return `#compare=a=${enc(a)}&b=${enc(b)}`; }

  // --- the form ----------------------------------------------------------------------

  const root = document.getElementById("compare-view");
  if (!root) return;

  const pickA = h("input", { type: "text", id: "compare-a", name: "a", list: "compare-designs", autocomplete: "off", spellcheck: "false", placeholder: "id or name" });
  const pickB = h("input", { type: "text", id: "compare-b", name: "b", list: "compare-designs", autocomplete: "off", spellcheck: "false", placeholder: "id or name" });
  const docB = h("textarea", { id: "compare-doc", rows: "8", spellcheck: "false", autocomplete: "off", "aria-describedby": "compare-doc-hint" });
  const formErrors = h("div", { id: "compare-errors", role: "alert" });
  const compareButton = h("button", { type: "submit", class: "primary", id: "compare-button" }, "Compare");
  const swapButton = h("button", { type: "button", id: "compare-swap" }, "Swap a and b");
  const form = h("form", { class: "compare-form", id: "compare-form", novalidate: true, "aria-label": "Pick two designs to compare" },
    h("datalist", { id: "compare-designs" }),
    h("div", { class: "compare-picks" },
      h("div", {}, h("label", { for: "compare-a" }, "Design a"), pickA),
      h("div", {}, h("label", { for: "compare-b" }, "Design b"), pickB),
      h("div", { class: "compare-buttons" }, compareButton, swapButton)),
    h("details", { id: "compare-doc-part" },
      h("summary", {}, "Or paste a document for b"),
      h("label", { for: "compare-doc" }, "Document for b (YAML or JSON)"), docB,
      h("p", { class: "hint", id: "compare-doc-hint" },
        "When given, it is compared with a instead of the stored design b. A pasted document is not stored: the comparison has no address to share and no diagram or 3-D view of b.")),
    formErrors);
  const out = h("div", { id: "compare-out", "aria-live": "polite", tabindex: "-1" },
    h("p", { class: "empty" }, "Pick two designs (or open a design and choose “Compare with…”): the levels at which they are equal, the mapping and the differences appear here."));
  root.replaceChildren(form, out);

  form.addEventListener("submit", async (event) => {
    event.preventDefault();
    formErrors.replaceChildren();
    for (const input of [pickA, pickB, docB]) input.removeAttribute("aria-invalid");
    const a = await resolveId(pickA.value);
    const document_ = docB.value.trim();
    const b = document_ ? null : await resolveId(pickB.value);
    const missing = [];
    if (!a) missing.push({ field: "a", message: "pick design a" });
    if (!b && !document_) missing.push({ field: "b", message: "pick design b, or paste a document for it" });
    if (missing.length) {
      for (const m of missing) (m.field === "a" ? pickA : pickB).setAttribute("aria-invalid", "true");
      formErrors.replaceChildren(problemBox({ problem: { errors: missing } }, "Two designs are needed"));
      (missing[0].field === "a" ? pickA : pickB).focus();
      return;
    }
    if (document_) { runDocument(a, document_); return; }
    const target = compareHash(a, b);
    if (location.hash !== target) location.hash = target;   // hashchange compares them
    else compareStored(a, b, { focus: true });
  });
  swapButton.addEventListener("click", () => { [pickA.value, pickB.value] = [pickB.value, pickA.value]; });
  pickA.addEventListener("focus", fillSuggestions, { once: true });
  pickB.addEventListener("focus", fillSuggestions, { once: true });

  // Escape in the result closes it (back to the empty form).
  out.addEventListener("keydown", (event) => {
    if (event.key !== "Escape" || event.target.closest("select")) return;
    event.preventDefault();
    closeComparison();
  });

  function closeComparison() {
    state.seq++;
    state.current = null;
    fill(out, h("p", { class: "empty" }, "Pick two designs: the comparison appears here."));
    if (location.hash.startsWith("#compare=")) history.pushState(null, "", "#compare");
    pickA.focus();
  }

  // --- the comparison ------------------------------------------------------------------

  const state = { seq: 0, current: null };

  function levelsPart(result) {
    return h("table", { class: "facts small compare-levels" },
      h("caption", { class: "sr-only" }, "Levels at which a and b are equal"),
      h("thead", {}, h("tr", {}, h("th", { scope: "col" }, "Level"), h("th", { scope: "col" }, "a and b"))),
      h("tbody", {}, LEVELS.filter(([key]) => key in result).map(([key, label, what]) => {
        const equal = result[key] === true;
        return h("tr", { "data-level": key, "data-equal": String(equal) },
          h("th", { scope: "row" }, label, h("br"), h("span", { class: "hint" }, what)),
          h("td", {}, h("span", { class: equal ? "agree" : "differ" }, equal ? "✓ equal" : "✗ different")));
      })));
  }

  function similarityPart(result) {
    const value = Number(result.similarity);
    const percent = Math.round(value * 1000) / 10;
    return h("div", { class: "compare-similarity" },
      h("dl", { class: "figures-key compare-key" },
        h("div", {}, h("dt", {}, "Similarity"), h("dd", { id: "compare-similarity", "data-value": String(value) }, `${percent} %`,
          h("small", {}, `from ${METHODS[result.similarity_method] || result.similarity_method || "the graphs"}`))),
        h("div", {}, h("dt", {}, "Finest equal level"), h("dd", { class: "compare-finest" }, finest(result))),
        h("div", {}, h("dt", {}, "Differences"), h("dd", {}, (result.differences || []).length))),
      h("meter", { min: "0", max: "1", value: String(value), class: "compare-meter", "aria-label": `similarity ${percent} %` }));
  }

  function finest(result) {
    const equal = LEVELS.filter(([key]) => result[key] === true);
    return equal.length ? equal[equal.length - 1][1] : "none";
  }

  function differencesPart(result) {
    const items = result.differences || [];
    const part = h("div", { class: "detail-part compare-differences" }, h("h4", {}, `Differences (${items.length})`));
    if (!items.length) {
      part.append(h("p", { class: "hint" }, result.topology
        ? "None: the two designs have the same topology."
        : "None listed."));
      return part;
    }
    part.append(h("ul", { class: "refs" }, items.map((d) => h("li", { "data-kind": d.kind || "" },
      d.kind ? [h("span", { class: "badge" }, d.kind), " "] : null, d.message || JSON.stringify(d)))));
    return part;
  }

  /** The joint mapping as a table, each pair with its colour; links below it. */
  function mappingPart(result, colours) {
    const part = h("div", { class: "detail-part compare-mapping" });
    const mapping = result.mapping;
    if (!mapping) {
      part.append(h("h4", {}, "Mapping"), h("p", { class: "hint" }, "No mapping: the compositions differ, so no joint of a corresponds to one of b."));
      return part;
    }
    const joints = Object.entries(mapping.joints || {});
    const links = Object.entries(mapping.links || {});
    const level = result.topology ? "topology" : "composition";
    part.append(h("h4", {}, `Joint mapping (${plural(joints.length, "joint")}, at the ${level} level)`),
      h("p", { class: "hint" }, "A joint of a and its image in b share a colour in the table, both diagrams and both 3-D views. Hover a row to pick the pair out."));
    const rows = joints.map(([ja, jb], i) => {
      const swatch = h("span", { class: "cmp-swatch", style: `background:${colours[i]}`, "aria-hidden": "true" });
      const row = h("tr", { "data-a": ja, "data-b": jb, style: `--pair:${colours[i]}` },
        h("td", { class: "mono" }, swatch, ja), h("td", { "aria-hidden": "true" }, "→"), h("td", { class: "mono" }, jb));
      row.addEventListener("mouseenter", () => pickPair(ja, jb));
      row.addEventListener("mouseleave", () => pickPair(null, null));
      return row;
    });
    part.append(h("div", { class: "scroll", role: "region", tabindex: "0", "aria-label": "Joint mapping" },
      h("table", { class: "small compare-joints" },
        h("thead", {}, h("tr", {}, h("th", { scope: "col" }, "Joint of a"), h("th", { scope: "col" }, h("span", { class: "sr-only" }, "maps to")), h("th", { scope: "col" }, "Joint of b"))),
        h("tbody", {}, rows))));
    if (links.length) {
      part.append(h("details", {}, h("summary", {}, `Link mapping (${links.length})`),
        h("p", { class: "mono hint" }, links.map(([la, lb]) => `${la} → ${lb}`).join(", "))));
    }
    return part;
  }

  /** Pick a mapped pair out in both diagrams and 3-D views (null: none). */
  function pickPair(ja, jb) {
    for (const [side, joint] of [["a", ja], ["b", jb]]) {
      const column = out.querySelector(`.compare-side[data-side="${side}"]`);
      if (!column) continue;
      for (const svg of column.querySelectorAll("svg.v3d-svg")) {
        svg.classList.toggle("v3d-highlighting", !!joint);
        for (const g of svg.querySelectorAll(".v3d-axis, .v3d-centre")) g.classList.toggle("hl", g.dataset.joint === joint);
      }
      for (const g of column.querySelectorAll(".cmp-diagram g.joint")) g.classList.toggle("cmp-picked", g.dataset.joint === joint);
    }
  }

  /** Colour a rendered 3-D view's axes by the mapping (colours: joint id -> colour). */
  function colour3d(svg, colours, byMapping) {
    for (const node of svg.querySelectorAll(".v3d-axis line, .v3d-axis .v3d-point, .v3d-centre")) {
      const joint = node.closest("[data-joint]");
      if (!joint) continue;
      if (node.dataset.legStroke === undefined) node.dataset.legStroke = node.getAttribute("stroke") || "";
      const wanted = byMapping ? colours.get(joint.dataset.joint) : null;
      node.setAttribute("stroke", wanted || node.dataset.legStroke);
    }
    svg.dataset.colouring = byMapping ? "mapping" : "legs";
  }

  function colourDiagram(svg, colours) {
    for (const g of svg.querySelectorAll("g.joint[data-joint]")) {
      const wanted = colours.get(g.dataset.joint);
      if (!wanted) continue;
      g.classList.add("cmp-mapped");
      g.style.setProperty("--pair", wanted);
      for (const node of g.querySelectorAll("circle, rect, ellipse, path")) {
        if (node.getAttribute("stroke") && node.getAttribute("stroke") !== "none") node.setAttribute("stroke", wanted);
      }
    }
    for (const text of svg.querySelectorAll("text.joint-id")) {
      // the label is a sibling of its joint group's shapes: find the group it sits in
      const g = text.closest("g.joint[data-joint]");
      const wanted = g && colours.get(g.dataset.joint);
      if (wanted) { text.setAttribute("fill", wanted); text.setAttribute("font-weight", "bold"); }
    }
  }

  /** The composition diagram drawn inline (so that its joints can be coloured). */
  function diagramPart(id, name, colours) {
    const src = `/designs/${enc(id)}/diagram.svg`;
    const holder = h("div", { class: "diagram-scroll", role: "region", tabindex: "0", "aria-label": `Composition diagram of ${name} (scrolls sideways on a narrow screen)`, "aria-busy": "true" },
      h("p", { class: "status" }, "Drawing the diagram…"));
    const figure = h("figure", { class: "diagram cmp-diagram" }, holder,
      h("figcaption", {}, "Composition diagram. ", h("a", { href: src }, "Open the SVG")));
    fetch(src, { headers: { accept: SVG_TYPE } }).then(async (response) => {
      if (!response.ok) throw new Error(`HTTP ${response.status}`);
      const parsed = new DOMParser().parseFromString(await response.text(), SVG_TYPE);
      const svg = parsed.documentElement;
      if (svg.nodeName !== "svg") throw new Error("not an SVG drawing");
      // the service escapes every text; leave out anything active all the same
      for (const node of svg.querySelectorAll("script, foreignObject")) node.remove();
      for (const node of [svg, ...svg.querySelectorAll("*")]) {
        for (const attr of [...node.attributes]) if (/^on/i.test(attr.name)) node.removeAttribute(attr.name);
      }
      const drawing = document.importNode(svg, true);
      drawing.setAttribute("aria-label", `Composition diagram of ${name}`);
      drawing.removeAttribute("width");
      drawing.removeAttribute("height");
      drawing.classList.add("cmp-diagram-svg");
      colourDiagram(drawing, colours);
      holder.replaceChildren(drawing);
    }).catch(() => {
      holder.replaceChildren(h("p", { class: "hint" }, "The diagram could not be drawn."));
    }).finally(() => holder.setAttribute("aria-busy", "false"));
    return figure;
  }

  function sidePart(side, record, colours) {
    const column = h("section", { class: "compare-side", "data-side": side, "aria-labelledby": `compare-${side}-title` },
      h("h3", { id: `compare-${side}-title` }, h("span", { class: "badge" }, side), " ", record.id ? designLink(record.id, record.name) : record.name),
      record.notation !== undefined
        ? h("p", { class: "sub" }, `${record.architecture}, ${plural(record.legs, "leg")} · `, notation(record.notation), " · ",
          h("span", { class: "motion" }, record.motion), ` · DOF ${record.dof}, DOM ${record.dom}`)
        : h("p", { class: "sub" }, "A pasted document, not stored."));
    if (!record.id) {
      column.append(h("p", { class: "hint" }, "Store the document to see its diagram and 3-D view."));
      return column;
    }
    column.append(diagramPart(record.id, record.name, colours));
    const part = view3dPart();
    if (!part) {
      column.append(h("p", { class: "hint" }, "The 3-D view is not available on this page."));
      return column;
    }
    const view = part(record);
    view.classList.add("cmp-v3d");
    column.append(view);
    // the renderer draws once the scene has come: colour its axes by the mapping then
    const colourWhenDrawn = () => {
      const svg = view.querySelector("svg.v3d-svg");
      if (!svg) return false;
      colour3d(svg, colours, true);
      return true;
    };
    if (!colourWhenDrawn()) {
      const observer = new MutationObserver(() => { if (colourWhenDrawn()) observer.disconnect(); });
      observer.observe(view, { childList: true, subtree: true });
    }
    return column;
  }

  function colourToggle() {
    const button = h("button", { type: "button", id: "compare-colouring", "aria-pressed": "true" }, "Colour the 3-D views by the mapping");
    button.addEventListener("click", () => {
      const byMapping = button.getAttribute("aria-pressed") !== "true";
      button.setAttribute("aria-pressed", String(byMapping));
      for (const svg of out.querySelectorAll(".compare-side svg.v3d-svg")) {
        const side = svg.closest(".compare-side").dataset.side;
        colour3d(svg, out.pairColours[side], byMapping);
      }
    });
    return button;
  }

  function render(result, recordA, recordB) {
    const pairs = Object.entries((result.mapping && result.mapping.joints) || {});
    const colours = palette(pairs.length);
    const coloursA = new Map(pairs.map(([ja], i) => [ja, colours[i]]));
    const coloursB = new Map(pairs.map(([, jb], i) => [jb, colours[i]]));
    out.pairColours = { a: coloursA, b: coloursB };
    const shareable = recordA.id && recordB.id;
    fill(out,
      h("div", { class: "runs-head" },
        h("h3", { id: "compare-title", tabindex: "-1" }, `${recordA.name} and ${recordB.name}`),
        h("button", { type: "button", id: "compare-close", onclick: closeComparison, "aria-label": "Close the comparison" }, "Close")),
      shareable
        ? h("p", { class: "hint" }, "This comparison's address: ", h("a", { href: compareHash(recordA.id, recordB.id), id: "compare-link" }, "link to share"),
          " · ", h("a", { href: compareHash(recordB.id, recordA.id) }, "b against a"))
        : h("p", { class: "hint" }, "A pasted document has no address to share."),
      h("div", { class: "compare-summary" },
        h("div", {}, similarityPart(result), levelsPart(result)),
        h("div", {}, mappingPart(result, colours), pairs.length ? h("p", {}, colourToggle()) : null)),
      differencesPart(result),
      h("div", { class: "compare-pair" }, sidePart("a", recordA, coloursA), sidePart("b", recordB, coloursB)));
  }

  function busy(message) {
    out.setAttribute("aria-busy", "true");
    fill(out, h("p", { class: "status", role: "status" }, message));
  }

  async function compareStored(a, b, { focus = true } = {}) {
    const seq = ++state.seq;
    state.current = `${a}\n${b}`;
    pickA.value = a;
    pickB.value = b;
    docB.value = "";
    compareButton.disabled = true;
    busy("Comparing the two designs…");
    try {
      const [result, recordA, recordB] = await Promise.all([
        api("/compare", { method: "POST", headers: { "content-type": "application/json", accept: "application/json" }, body: JSON.stringify({ a, b }) }),
        api(`/designs/${enc(a)}`),
        api(`/designs/${enc(b)}`),
      ]);
      if (seq !== state.seq) return;
      render(result.data, recordA.data, recordB.data);
      if (focus) $("#compare-title").focus({ preventScroll: true });
    } catch (error) {
      if (seq !== state.seq) return;
      state.current = null;
      const field = ((error.problem && error.problem.errors) || []).map((e) => e.field);
      if (field.includes("a")) pickA.setAttribute("aria-invalid", "true");
      if (field.includes("b")) pickB.setAttribute("aria-invalid", "true");
      fill(out, problemBox(error, error.status === 404 ? "No such design" : "The designs could not be compared"));
    } finally {
      if (seq === state.seq) { out.setAttribute("aria-busy", "false"); compareButton.disabled = false; }
    }
  }

  /** A stored design a against a pasted document b: the body is JSON, or YAML with b indented. */
  async function runDocument(a, text) {
    const seq = ++state.seq;
    state.current = null;
    compareButton.disabled = true;
    busy("Comparing the design with the document…");
    let body;
    let type = "application/json";
    try {
      body = JSON.stringify({ a, b: JSON.parse(text) });
    } catch (exc) {
      type = "application/yaml";
      body = `a: ${JSON.stringify(a)}\nb:\n${text.split("\n").map((line) => `  ${line}`).join("\n")}\n`;
    }
    try {
      const [result, recordA] = await Promise.all([
        api("/compare", { method: "POST", headers: { "content-type": type, accept: "application/json" }, body }),
        api(`/designs/${enc(a)}`),
      ]);
      if (seq !== state.seq) return;
      render(result.data, recordA.data, { id: null, name: result.data.b.name });
      $("#compare-title").focus({ preventScroll: true });
    } catch (error) {
      if (seq !== state.seq) return;
      const fields = ((error.problem && error.problem.errors) || []).map((e) => e.field || "");
      if (fields.some((f) => f.startsWith("b") || f === "body")) docB.setAttribute("aria-invalid", "true");
      fill(out, problemBox(error, "The design and the document could not be compared"));
    } finally {
      if (seq === state.seq) { out.setAttribute("aria-busy", "false"); compareButton.disabled = false; }
    }
  }

  // --- "Compare with…" in a design's details ----------------------------------------

  function compareWithPart(record) {
    const input = h("input", { type: "text", id: "compare-with", list: "compare-designs", autocomplete: "off", spellcheck: "false", placeholder: "id or name" });
    const error = h("p", { class: "field-error", id: "compare-with-error", hidden: true });
    input.setAttribute("aria-describedby", error.id);
    input.addEventListener("focus", fillSuggestions, { once: true });
    const withForm = h("form", { class: "iso-form compare-with", "aria-label": `Compare ${record.name} with another design` },
      h("div", {}, h("label", { for: "compare-with" }, "Compare with…"), input, error),
      h("button", { type: "submit" }, "Compare"));
    withForm.addEventListener("submit", async (event) => {
      event.preventDefault();
      const other = await resolveId(input.value);
      if (!other) {
        input.setAttribute("aria-invalid", "true");
        error.textContent = "pick a design to compare with";
        error.hidden = false;
        input.focus();
        return;
      }
      location.hash = compareHash(record.id, other);
    });
    return h("div", { class: "detail-part" }, h("h4", {}, "Compare"), withForm);
  }
  page.detailParts.push(compareWithPart);

  // --- the route ------------------------------------------------------------------------

  page.views.compare = (params, { focus = true } = {}) => {
    const section = document.getElementById("compare");
    if (section) section.scrollIntoView({ block: "start" });
    const a = params.get("a");
    const b = params.get("b");
    // each module's route() asks again: a pair shown (or on its way) is not fetched twice
    if (a && b && state.current === `${a}\n${b}`) return;
    if (a && b) compareStored(a, b, { focus });
    else {
      if (a) pickA.value = a;
      if (focus) (a ? pickB : pickA).focus({ preventScroll: true });
    }
  };
  page.compare = { hash: compareHash };
  page.route();
})();
