/*
 * The page's class tree and charts, in its Classes section (#classes, and
 * #classes=motion=M&architecture=A&topology=KEY for a class's members): the
 * catalogue by motion type, then architecture (GET /classes), then topology class
 * (GET /classes/topology: the designs grouped by topology key), with counts; the
 * designs per motion type and the sizes of the topology classes as inline SVG
 * charts. Each class opens its members. The facets of the inline script stay below.
 */
(() => {
  "use strict";
  const page = window.manipcat;
  if (!page) return;
  const { api, h, fill, plural, problemBox, designLink, notation } = page;
  const enc = encodeURIComponent;
  const NS = "http://www.w3.org/2000/svg";
  const MOTIONS = [];
  for (let t = 0; t <= 3; t++) for (let r = 0; r <= 3; r++) MOTIONS.push(`${t}T${r}R`);
  const ARCHITECTURES = ["serial", "parallel"];
  /** Above this many designs the topology classes are loaded on request (GET /classes/topology). */
  const AUTO_LOAD = 20000;

  const root = document.getElementById("classes-tree-view");
  if (!root) return;

  function s(tag, attrs, ...children) {
    const node = document.createElementNS(NS, tag);
    for (const [name, value] of Object.entries(attrs || {})) {
      if (value !== null && value !== undefined && value !== false) node.setAttribute(name, String(value));
    }
    for (const child of children.flat()) {
      if (child === null || child === undefined || child === false) continue;
      node.append(child instanceof Node ? child : document.createTextNode(String(child)));
    }
    return node;
  }

  const model = {
    total: 0,
    motion: new Map(),         // motion -> [ids]
    architecture: new Map(),   // id -> architecture
    records: new Map(),        // id -> {id, name, notation, topology}
    topologyLoaded: false,
    loading: null,
  };

  function classHash(params) {
    const query = Object.entries(params).filter(([, v]) => v).map(([k, v]) => `${k}=${enc(v)}`).join("&");
    return query ? `#classes=${query}` : "#classes";
  }

  const motionOrder = (a, b) => (MOTIONS.indexOf(a) - MOTIONS.indexOf(b)) || a.localeCompare(b);

  /** The ids of a motion type and (optionally) an architecture and a topology class. */
  function members({ motion, architecture, topology }) {
    let ids = motion ? (model.motion.get(motion) || []) : [...model.architecture.keys()];
    if (architecture) ids = ids.filter((id) => model.architecture.get(id) === architecture);
    if (topology) ids = ids.filter((id) => (model.records.get(id) || {}).topology === topology);
    return ids;
  }

  /** Topology classes of a list of ids: [{key, ids}], largest first. */
  function topologyClasses(ids) {
    const groups = new Map();
    for (const id of ids) {
      const record = model.records.get(id);
      if (!record) continue;
      if (!groups.has(record.topology)) groups.set(record.topology, []);
      groups.get(record.topology).push(id);
    }
    return [...groups.entries()].map(([key, list]) => ({ key, ids: list }))
      .sort((x, y) => y.ids.length - x.ids.length || nameOf(x.ids[0]).localeCompare(nameOf(y.ids[0])));
  }

  const nameOf = (id) => (model.records.get(id) || {}).name || id;

  function classLabel(ids) {
    const notations = [...new Set(ids.map((id) => (model.records.get(id) || {}).notation).filter(Boolean))];
    return `${notations.join(" / ")}: ${ids.map(nameOf).join(", ")}`;
  }

  // --- loading ----------------------------------------------------------------------

  async function loadTree() {
    const { data } = await api("/classes");
    model.total = data.total;
    model.motion = new Map(Object.entries(data.classes.motion || {}).map(([m, entry]) => [m, entry.designs || []]));
    model.architecture = new Map();
    for (const [arch, entry] of Object.entries(data.classes.architecture || {})) {
      for (const id of entry.designs || []) model.architecture.set(id, arch);
    }
    model.counts = data.classes.motion || {};
  }

  /** The topology classes and their members, in one request (GET /classes/topology). */
  function loadTopology() {
    if (model.loading) return model.loading;
    const progress = root.querySelector("#classes-topology-status");
    if (progress) progress.textContent = "Reading the topology classes…";
    model.loading = (async () => {
      const { data } = await api("/classes/topology");
      for (const cls of data.classes) {
        for (const d of cls.designs) {
          model.records.set(d.id, { id: d.id, name: d.name, notation: d.notation, topology: cls.key });
        }
      }
      model.topologyLoaded = true;
    })();
    model.loading.catch(() => { model.loading = null; });
    return model.loading;
  }

  // --- the charts -------------------------------------------------------------------

  /** Designs per motion type: one horizontal bar each, a link to its members. */
  function motionChart() {
    const motions = [...model.motion.keys()].sort(motionOrder);
    const counts = motions.map((m) => model.motion.get(m).length);
    const max = Math.max(1, ...counts);
    const row = 24, left = 58, width = 480, barMax = width - left - 44;
    const height = motions.length * row + 8;
    const summary = motions.map((m, i) => `${m} ${counts[i]}`).join(", ");
    const svg = s("svg", { class: "chart chart-motion", viewBox: `0 0 ${width} ${height}`, role: "group", "aria-label": `Designs per motion type: ${summary}` },
      motions.map((m, i) => {
        const y = 4 + i * row;
        const w = Math.max(2, (counts[i] / max) * barMax);
        return s("a", { href: classHash({ motion: m }), "data-motion": m, "data-count": counts[i], "aria-label": `${m}: ${plural(counts[i], "design")}` },
          s("title", {}, `${m}: ${plural(counts[i], "design")}`),
          s("rect", { class: "chart-hit", x: 0, y, width, height: row - 2, fill: "transparent" }),
          s("text", { class: "chart-label", x: left - 8, y: y + row / 2 + 2, "text-anchor": "end" }, m),
          s("rect", { class: "chart-bar", x: left, y: y + 3, width: w.toFixed(1), height: row - 8, rx: 2 }),
          s("text", { class: "chart-value", x: (left + w + 6).toFixed(1), y: y + row / 2 + 2 }, counts[i]));
      }));
    return h("figure", { class: "chart-figure" }, h("figcaption", {}, h("strong", {}, "Designs per motion type"),
      h("span", { class: "hint" }, ` (${plural(model.total, "design")}; select a bar for its designs)`)), svg);
  }

  /** How many topology classes have 1, 2, … designs. */
  function sizeChart() {
    const figure = h("figure", { class: "chart-figure", id: "classes-size-chart" });
    const caption = h("figcaption", {}, h("strong", {}, "Sizes of the topology classes"));
    if (!model.topologyLoaded) {
      fill(figure, caption, h("p", { class: "hint" }, "Shown once the topology classes are read."));
      return figure;
    }
    const classes = topologyClasses([...model.architecture.keys()]);
    const bySize = new Map();
    for (const c of classes) bySize.set(c.ids.length, (bySize.get(c.ids.length) || 0) + 1);
    const largest = Math.max(1, ...bySize.keys());
    const sizes = Array.from({ length: largest }, (_, i) => i + 1);
    const most = Math.max(1, ...bySize.values());
    const width = 480, height = 210, left = 34, bottom = 34, top = 14;
    const plotH = height - bottom - top;
    const step = (width - left - 8) / sizes.length;
    const bar = Math.min(56, step * 0.72);
    const ticks = [...new Set([0, Math.ceil(most / 2), most])];
    const summary = sizes.map((n) => `${bySize.get(n) || 0} of size ${n}`).join(", ");
    const svg = s("svg", { class: "chart chart-sizes", viewBox: `0 0 ${width} ${height}`, role: "img", "aria-label": `${plural(classes.length, "topology class", "topology classes")}: ${summary}` },
      ticks.map((t) => {
        const y = top + plotH - (t / most) * plotH;
        return s("g", { class: "chart-tick" },
          s("line", { x1: left, x2: width - 4, y1: y.toFixed(1), y2: y.toFixed(1) }),
          s("text", { x: left - 6, y: (y + 4).toFixed(1), "text-anchor": "end" }, t));
      }),
      sizes.map((n, i) => {
        const count = bySize.get(n) || 0;
        const hgt = (count / most) * plotH;
        const x = left + i * step + (step - bar) / 2;
        return s("g", { class: "chart-column", "data-size": n, "data-classes": count },
          s("title", {}, `${plural(count, "class", "classes")} of ${plural(n, "design")}`),
          s("rect", { class: "chart-bar", x: x.toFixed(1), y: (top + plotH - hgt).toFixed(1), width: bar.toFixed(1), height: Math.max(0, hgt).toFixed(1), rx: 2 }),
          count ? s("text", { class: "chart-value", x: (x + bar / 2).toFixed(1), y: (top + plotH - hgt - 4).toFixed(1), "text-anchor": "middle" }, count) : null,
          s("text", { class: "chart-label", x: (x + bar / 2).toFixed(1), y: height - bottom + 16, "text-anchor": "middle" }, n));
      }),
      s("text", { class: "chart-axis", x: left + (width - left) / 2, y: height - 4, "text-anchor": "middle" }, "designs in the class"));
    fill(figure, h("figcaption", {}, h("strong", {}, "Sizes of the topology classes"),
      h("span", { class: "hint" }, ` (${plural(classes.length, "class", "classes")}; the largest has ${plural(largest, "design")})`)), svg);
    return figure;
  }

  // --- the tree ---------------------------------------------------------------------

  function openButton(params, ids, text) {
    return h("button", { type: "button", class: "link ctree-open", "data-count": ids.length,
      onclick: () => { location.hash = classHash(params); } }, text);
  }

  function tree() {
    const motions = [...model.motion.keys()].sort(motionOrder);
    const list = h("ul", { class: "ctree", id: "classes-tree", "aria-label": "Class tree: motion type, architecture, topology class" });
    for (const motion of motions) {
      const ids = members({ motion });
      const archs = ARCHITECTURES.concat([...new Set(ids.map((id) => model.architecture.get(id)))].filter((a) => !ARCHITECTURES.includes(a)))
        .filter((arch) => ids.some((id) => model.architecture.get(id) === arch));
      const sub = h("ul", {}, archs.map((architecture) => {
        const archIds = members({ motion, architecture });
        const topo = model.topologyLoaded ? topologyClasses(archIds) : null;
        return h("li", { "data-architecture": architecture },
          h("details", { class: "ctree-arch" },
            h("summary", {}, architecture, " ", h("span", { class: "count", "data-count": archIds.length }, archIds.length)),
            h("p", {}, openButton({ motion, architecture }, archIds, `List the ${plural(archIds.length, "design")}`)),
            topo
              ? h("ul", { class: "ctree-topology" }, topo.map((c) => h("li", { "data-topology": c.key },
                openButton({ motion, architecture, topology: c.key }, c.ids, classLabel(c.ids)),
                " ", h("span", { class: "count", "data-count": c.ids.length }, c.ids.length))))
              : h("p", { class: "hint" }, "Topology classes: not read yet.")));
      }));
      list.append(h("li", { "data-motion": motion },
        h("details", { class: "ctree-motion" },
          h("summary", {}, h("span", { class: "motion" }, motion), " ", h("span", { class: "count", "data-count": ids.length }, ids.length)),
          h("p", {}, openButton({ motion }, ids, `List the ${plural(ids.length, "design")}`)),
          sub)));
    }
    return list;
  }

  // --- the members of a class -------------------------------------------------------

  const panel = h("div", { id: "class-members", class: "class-members", hidden: true, tabindex: "-1", "aria-labelledby": "class-members-title" });

  function closeMembers() {
    panel.hidden = true;
    panel.replaceChildren();
    if (location.hash.startsWith("#classes=")) history.pushState(null, "", "#classes");
    const first = root.querySelector("#classes-tree summary");
    if (first) first.focus();
  }
  panel.addEventListener("keydown", (event) => {
    if (event.key === "Escape") { event.preventDefault(); closeMembers(); }
  });

  function showInCatalogue({ motion, architecture }) {
    const filters = document.getElementById("filters");
    if (!filters) return;
    for (const name of ["q", "architecture", "legs", "notation", "dof", "dom", "motion", "overconstrained"]) {
      if (filters.elements[name]) filters.elements[name].value = "";
    }
    if (motion) filters.elements.motion.value = motion;
    if (architecture) filters.elements.architecture.value = architecture;
    filters.requestSubmit();
    document.getElementById("catalogue").scrollIntoView({ block: "start" });
  }

  async function openMembers(params, { focus = true } = {}) {
    const { motion, architecture, topology } = params;
    if (topology && !model.topologyLoaded) {
      panel.hidden = false;
      fill(panel, h("p", { class: "status" }, "Reading the topology classes…"));
      await loadTopology();
      render();
    }
    const ids = members(params);
    const title = [motion, architecture, topology ? "one topology class" : null].filter(Boolean).join(", ") || "every design";
    panel.hidden = false;
    const names = ids.map((id) => model.records.get(id)).filter(Boolean);
    const listing = names.length === ids.length
      ? h("ul", { class: "refs class-member-list" }, ids.map((id) => {
        const r = model.records.get(id);
        return h("li", { "data-id": id }, designLink(id, r.name), " ", notation(r.notation),
          ids.length > 1 && id !== ids[0] && page.compare ? [" · ", h("a", { href: page.compare.hash(ids[0], id) }, `compare with ${nameOf(ids[0])}`)] : null);
      }))
      : null;
    fill(panel,
      h("div", { class: "runs-head" },
        h("h3", { id: "class-members-title", tabindex: "-1" }, `${title}: ${plural(ids.length, "design")}`),
        h("button", { type: "button", onclick: closeMembers, "aria-label": "Close the class's designs" }, "Close")),
      topology ? h("p", { class: "hint mono", title: "topology key" }, topology) : null,
      listing || h("p", { class: "status" }, "Loading the names…"),
      !topology ? h("p", {}, h("button", { type: "button", class: "ctree-catalogue", onclick: () => showInCatalogue(params) }, "Show them in the catalogue")) : null);
    if (!listing) {
      // the names come with the topology classes, read in one request
      await loadTopology();
      return openMembers(params, { focus });
    }
    if (focus) panel.querySelector("#class-members-title").focus({ preventScroll: true });
    panel.scrollIntoView({ block: "nearest" });
  }

  // --- the whole view ---------------------------------------------------------------

  function render() {
    const open = new Set([...root.querySelectorAll("details[open]")].map((d) => d.closest("li").dataset.motion || `${d.closest("li").parentElement.closest("li").dataset.motion}/${d.closest("li").dataset.architecture}`));
    const status = model.topologyLoaded
      ? h("p", { class: "hint", id: "classes-topology-status" }, `${plural(topologyClasses([...model.architecture.keys()]).length, "topology class", "topology classes")} among ${plural(model.total, "design")}.`)
      : h("p", { class: "hint", id: "classes-topology-status" },
        model.total > AUTO_LOAD ? [`Topology classes need each design's record (${model.total} requests). `,
          h("button", { type: "button", id: "classes-topology-load", onclick: () => loadTopology().then(render, failed) }, "Read the topology classes")]
          : "Reading the topology classes…");
    const treeList = tree();
    for (const details of treeList.querySelectorAll("details")) {
      const li = details.closest("li");
      const key = li.dataset.motion || `${li.parentElement.closest("li").dataset.motion}/${li.dataset.architecture}`;
      if (open.has(key)) details.open = true;
    }
    root.replaceChildren(
      h("div", { class: "charts" }, motionChart(), sizeChart()),
      h("div", { class: "ctree-box" },
        h("h3", { id: "classes-tree-title" }, "Class tree"),
        h("p", { class: "hint" }, "Motion type, then architecture, then topology class (the designs isomorphic with the relations of their axes); the counts are of designs."),
        status, treeList),
      panel);
  }

  function failed(error) {
    const status = root.querySelector("#classes-topology-status");
    if (status) status.replaceChildren(problemBox(error, "The topology classes could not be read"));
  }

  let ready = null;
  function start() {
    if (!ready) {
      root.setAttribute("aria-busy", "true");
      ready = loadTree().then(() => {
        render();
        root.setAttribute("aria-busy", "false");
        if (model.total <= AUTO_LOAD) loadTopology().then(render, failed);
      }, (error) => {
        ready = null;
        root.setAttribute("aria-busy", "false");
        root.replaceChildren(problemBox(error, "The class tree could not be loaded"));
        throw error;
      });
    }
    return ready;
  }

  page.views.classes = async (params, { focus = true } = {}) => {
    const section = document.getElementById("classes");
    const wanted = { motion: params.get("motion"), architecture: params.get("architecture"), topology: params.get("topology") };
    try { await start(); } catch (error) { return; }
    if (!wanted.motion && !wanted.architecture && !wanted.topology) {
      if (!panel.hidden) { panel.hidden = true; panel.replaceChildren(); }
      if (section) section.scrollIntoView({ block: "start" });
      if (focus && section) section.querySelector("h2").focus({ preventScroll: true });
      return;
    }
    await openMembers(wanted, { focus });
  };

  start().catch(() => {});
  page.route();
})();
