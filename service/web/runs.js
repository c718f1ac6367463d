/*
 * The page's Import and Synthesis views (#import, #import=job=ID, #synthesis,
 * #synthesis=run=ID): a bulk import as a job (POST /designs/import?async=true, then
 * GET /jobs/{id}), and a synthesis run (POST /synthesis, then GET /synthesis/{id},
 * its designs and its report). Built on the helpers of window.manipcat.
 */
(() => {
  "use strict";

  const page = window.manipcat;
  if (!page) return;
  const { api, h, fill, plural, problemBox, designLink, notation } = page;
  const $ = (selector, root = document) => root.querySelector(selector);
  const enc = encodeURIComponent;

  const POLL_MS = 1000;
  const MOTIONS = [];
  for (let t = 0; t <= 3; t++) for (let r = 0; r <= 3; r++) if (t + r > 0) MOTIONS.push(`${t}T${r}R`);
  const QUALIFIERS = ["translational", "planar", "spherical", "Schoenflies"];
  const JOINT_TYPES = ["R", "P", "U", "S", "C"];
  const JOINT_NAMES = { R: "revolute", P: "prismatic", U: "universal", S: "spherical", C: "cylindrical" };

  /** The requirements of examples/requirements/*.yaml. */
  const EXAMPLES = [
    {
      key: "3t0r", label: "3T0R translational",
      requirement: {
        name: "3T0R translational parallel manipulator", dof: 3, dom: 3, motion: "3T0R",
        qualifier: "translational", architecture: "parallel", legs: 3, identical_legs: true,
        leg_joints: [4, 5], joint_types: ["R", "P"], actuators: 3, actuator_placement: "base",
        parasitic_motion_allowed: false,
      },
    },
    {
      key: "3t1r", label: "3T1R Schoenflies",
      requirement: {
        name: "3T1R Schoenflies parallel manipulator", dof: 4, dom: 4, motion: "3T1R",
        qualifier: "Schoenflies", architecture: "parallel", legs: 4, identical_legs: true,
        leg_joints: [4, 7], joint_types: ["R", "P"], actuators: 4, actuator_placement: "base",
        size: { max: 1.5 },
      },
    },
    {
      key: "0t3r", label: "0T3R spherical",
      requirement: {
        name: "0T3R spherical parallel manipulator", dof: 3, dom: 3, motion: "0T3R",
        qualifier: "spherical", architecture: "parallel", legs: 3, identical_legs: true,
        leg_joints: [3, 3], joint_types: ["R"], actuators: 3, actuator_placement: "base",
      },
    },
  ];

  // --- shared ---------------------------------------------------------------------------

  const writes = { mode: "unknown" };   // "open" | "key" | "read-only" | "unknown"

  function keyInput() { return document.getElementById("api-key"); }
  function givenKey() { const input = keyInput(); return input ? input.value.trim() : ""; }

  /** The headers of a write: the analyser's API key, when one is given. */
  function writeHeaders(headers) {
    const key = givenKey();
    return key ? { ...headers, "X-API-Key": key } : headers;
  }

  function goToKey() {
    const input = keyInput();
    if (!input) return;
    input.scrollIntoView({ block: "center" });
    input.focus({ preventScroll: true });
  }

  /** What a write needs here, said in each view's hint line. */
  function updateWriteHints() {
    for (const hint of document.querySelectorAll("[data-write-hint]")) {
      const button = document.getElementById(hint.dataset.writeHint);
      if (button) button.disabled = writes.mode === "read-only" || button.dataset.busy === "true";
      if (writes.mode === "read-only") fill(hint, "This catalogue is read-only: nothing can be imported or stored.");
      else if (writes.mode === "open") fill(hint, "This catalogue takes writes without a key.");
      else if (writes.mode === "key" && givenKey()) fill(hint, "The API key given in the analyser is sent.");
      else if (writes.mode === "key") {
        fill(hint, "Writes need the catalogue's API key; it is entered once, in the analyser. ",
          h("button", { type: "button", class: "link", onclick: goToKey }, "Enter the key"));
      } else fill(hint, "If the catalogue has an API key, enter it once in the analyser.");
    }
  }

  async function probeWrites() {
    try {
      const { data } = await api("/health");
      writes.mode = data.read_only ? "read-only" : data.api_key_required ? "key" : "open";
    } catch (error) {
      writes.mode = "unknown";
    }
    updateWriteHints();
  }

  function setBusy(button, busy) {
    button.dataset.busy = busy ? "true" : "false";
    button.disabled = busy || writes.mode === "read-only";
  }

  /** A problem, with a way to the key field when the key was refused. */
  function writeProblem(error, heading) {
    const box = problemBox(error, heading);
    const fields = ((error.problem && error.problem.errors) || []).map((e) => e.field);
    if (error.status === 401 || fields.includes("X-API-Key")) {
      const input = keyInput();
      if (input) input.setAttribute("aria-invalid", "true");
      box.append(h("p", {}, h("button", { type: "button", onclick: goToKey }, "Enter the API key")));
    }
    return box;
  }

  /** Re-list the catalogue after a write (its filters kept), unless a class is shown. */
  function refreshCatalogue() {
    const filters = document.getElementById("filters");
    if (filters && !page.state.classSet && typeof filters.requestSubmit === "function") filters.requestSubmit();
  }

  function figure(label, value, role) {
    return h("div", {}, h("dt", {}, label), h("dd", { "data-role": role }, value));
  }

  function number(value, digits = 3) {
    if (value === null || value === undefined || Number.isNaN(Number(value))) return "—";
    return String(+Number(value).toFixed(digits));
  }

  function statusText(status) {
    return { queued: "queued", running: "running", done: "done", failed: "failed" }[status] || String(status || "—");
  }

  /** Show a section of the page (and focus its heading when asked). */
  function showSection(id, focus) {
    const section = document.getElementById(id);
    if (!section) return;
    section.scrollIntoView({ block: "start" });
    if (focus) {
      const title = section.querySelector("h2");
      if (title) title.focus({ preventScroll: true });
    }
  }

  /** Bring a job's panel into view: the section beside a form, the panel itself below one. */
  function showOutput(section, panel) {
    if (window.matchMedia("(max-width: 1020px)").matches) document.getElementById(panel).scrollIntoView({ block: "start" });
    else showSection(section, false);
  }

  /** A labelled control with its hint and its error line (shown by markError). */
  function field(id, labelText, control, { hint, wide } = {}) {
    control.id = id;
    if (!control.name) control.name = id;
    const hintLine = hint ? h("p", { class: "hint", id: `${id}-hint` }, hint) : null;
    const errorLine = h("p", { class: "field-error", id: `${id}-error`, hidden: true });
    control.setAttribute("aria-describedby", [hintLine && hintLine.id, errorLine.id].filter(Boolean).join(" "));
    return h("div", { class: wide ? "wide" : null }, h("label", { for: id }, labelText), control, hintLine, errorLine);
  }

  function checkField(id, labelText, attrs) {
    const control = h("input", { type: "checkbox", id, name: id, ...attrs });
    const errorLine = h("p", { class: "field-error", id: `${id}-error`, hidden: true });
    control.setAttribute("aria-describedby", errorLine.id);
    return h("div", { class: "check-field" },
      h("p", { class: "check" }, control, h("label", { class: "check", for: id }, labelText)), errorLine);
  }

  function numberInput(attrs) {
    return h("input", { type: "number", step: "1", inputmode: "numeric", ...attrs });
  }

  function select(options, attrs) {
    return h("select", attrs || {}, options.map(([value, text]) => h("option", { value }, text)));
  }

  function clearErrors(root) {
    for (const line of root.querySelectorAll(".field-error")) { line.hidden = true; line.replaceChildren(); }
    for (const node of root.querySelectorAll("[aria-invalid]")) node.removeAttribute("aria-invalid");
  }

  /** Show a message next to a control; false when there is no such control. */
  function markError(id, message) {
    const control = document.getElementById(id);
    const line = document.getElementById(`${id}-error`);
    if (!control || !line) return false;
    control.setAttribute("aria-invalid", "true");
    if (line.textContent) line.append(h("br"));
    line.append(message);
    line.hidden = false;
    return true;
  }

  /** The control a problem's field names: the field, else its nearest parent listed. */
  function controlOf(map, fieldName) {
    let name = String(fieldName || "");
    while (name) {
      if (map[name]) return map[name];
      const parent = name.replace(/(\.[^.[\]]+|\[\d+\])$/, "");
      if (parent === name) break;
      name = parent;
    }
    return null;
  }

  // --- import ---------------------------------------------------------------------------

  const IMPORT_FORMATS = [
    ["auto", "by the file's name"],
    ["application/yaml", "YAML documents"],
    ["application/json", "a JSON array (or one object)"],
    ["application/x-ndjson", "JSON Lines"],
    ["application/xml", "URDF (one robot)"],
    ["application/zip", "a zip archive of such files"],
  ];

  const importState = { id: null, seq: 0, timer: null, watched: false };

  /** The media type of a file: as chosen, else by its name (the service reads an unknown one by its content). */
  function importType(file, chosen) {
    if (chosen !== "auto") return chosen;
    const name = file.name.toLowerCase();
    if (/\.ya?ml$/.test(name)) return "application/yaml";
    if (/\.(jsonl|ndjson)$/.test(name)) return "application/x-ndjson";
    if (name.endsWith(".json")) return "application/json";
    if (/\.(urdf|xml)$/.test(name)) return "application/xml";
    if (name.endsWith(".zip")) return "application/zip";
    return "text/plain";
  }

  function buildImport(root) {
    const file = h("input", { type: "file", accept: ".yaml,.yml,.json,.jsonl,.ndjson,.urdf,.xml,.zip,text/yaml,application/json,application/zip" });
    const format = select(IMPORT_FORMATS);
    const mode = select([["all-or-nothing", "all or nothing"], ["per-item", "per item"]]);
    const dedup = select([
      ["exact", "skip exact copies"],
      ["topology", "skip same topology"],
      ["none", "store every item"],
    ]);
    const endEffector = h("input", { type: "text", autocomplete: "off", spellcheck: "false", placeholder: "e.g. tool0" });
    const configuration = h("input", { type: "text", autocomplete: "off", spellcheck: "false", placeholder: "e.g. joint1=0.5,joint2=0 or generic" });
    const urdfBox = h("fieldset", { class: "runs-urdf", hidden: true },
      h("legend", {}, "URDF"),
      h("div", { class: "runs-grid" },
        field("imp-end-effector", "End-effector link", endEffector, { hint: "Empty: the link the chain ends at." }),
        field("imp-configuration", "Configuration", configuration, { hint: "Joint values (rad or m), or generic." })));
    const start = h("button", { type: "submit", class: "primary", id: "imp-start" }, "Start the import");
    const errors = h("div", { id: "imp-errors", role: "alert" });
    const formEl = h("form", { class: "runs-form", id: "import-form", novalidate: true, "aria-label": "Import designs" },
      h("div", { class: "runs-grid" },
        field("imp-file", "File", file, {
          wide: true,
          hint: "YAML documents (--- between them), a JSON array, JSON Lines, or one robot as URDF. " +
            "Archives and robot libraries are imported with the command line (manipcat import).",
        }),
        field("imp-format", "Read as", format),
        field("imp-mode", "Mode", mode),
        field("imp-dedup", "Duplicates", dedup),
        h("p", { class: "hint wide", id: "imp-mode-hint" },
          "All or nothing stores nothing when an item fails; per item stores the valid items and reports the others.")),
      urdfBox,
      h("p", { class: "hint", "data-write-hint": "imp-start" }, "Checking whether writes need a key…"),
      h("div", { class: "buttons" }, start),
      errors);
    const out = h("div", { class: "runs-out", id: "import-out" },
      h("h3", { id: "import-out-title", tabindex: "-1" }, "Import job"),
      h("p", { class: "empty" }, "Choose a file and start the import: its progress and the items that failed appear here."));
    fill(root, h("div", { class: "runs" }, formEl, out));
    mode.setAttribute("aria-describedby", `imp-mode-hint ${mode.getAttribute("aria-describedby")}`);

    const isUrdf = () => file.files.length > 0 && importType(file.files[0], format.value) === "application/xml";
    const showUrdf = () => { urdfBox.hidden = !isUrdf(); };
    file.addEventListener("change", () => { clearErrors(formEl); errors.replaceChildren(); showUrdf(); });
    format.addEventListener("change", showUrdf);

    formEl.addEventListener("submit", async (event) => {
      event.preventDefault();
      clearErrors(formEl);
      errors.replaceChildren();
      if (!file.files.length) {
        markError("imp-file", "choose a file to import");
        file.focus();
        return;
      }
      const chosen = file.files[0];
      const params = new URLSearchParams({ mode: mode.value, dedup: dedup.value, async: "true" });
      if (isUrdf()) {
        if (endEffector.value.trim()) params.set("end_effector", endEffector.value.trim());
        if (configuration.value.trim()) params.set("configuration", configuration.value.trim());
      }
      setBusy(start, true);
      errors.replaceChildren(h("p", { class: "status", role: "status" }, `Sending ${chosen.name}…`));
      try {
        const { data } = await api(`/designs/import?${params}`, {
          method: "POST",
          headers: writeHeaders({ "content-type": importType(chosen, format.value), accept: "application/json" }),
          body: chosen,
        });
        errors.replaceChildren();
        importState.watched = true;
        location.hash = `#import=job=${enc(data.job)}`;   // the view follows the job
      } catch (error) {
        const fields = ((error.problem && error.problem.errors) || []).map((e) => e.field);
        if (fields.includes("content-type")) format.setAttribute("aria-invalid", "true");
        if (fields.includes("body") || error.status === 413 || error.status === 415) file.setAttribute("aria-invalid", "true");
        errors.replaceChildren(writeProblem(error, "The import was not started"));
      } finally {
        setBusy(start, false);
      }
    });
  }

  function importSkeleton(id) {
    const out = $("#import-out");
    fill(out,
      h("div", { class: "runs-head" },
        h("h3", { id: "import-out-title", tabindex: "-1" }, "Import job ", h("span", { class: "mono" }, id)),
        h("span", { class: "badge", id: "imp-status", "data-status": "" }, "loading")),
      h("p", { class: "sub", id: "imp-summary" }),
      h("progress", { class: "runs-progress", id: "imp-progress", "aria-label": "Import progress" }),
      h("p", { class: "status", id: "imp-line", role: "status", "aria-live": "polite" }, "Reading the job…"),
      h("dl", { class: "runs-figures" },
        figure("Read", "—", "read"), figure("Stored", "—", "stored"),
        figure("Duplicates", "—", "duplicates"), figure("Failed", "—", "failed")),
      h("div", { id: "imp-outcome" }),
      h("div", { id: "imp-items" }));
  }

  function errorRows(report) {
    const rows = [];
    for (const e of (report && report.errors) || []) {
      const problems = Array.isArray(e.problems) && e.problems.length ? e.problems : [{ field: e.field, message: e.message }];
      problems.forEach((p) => rows.push({ position: e.position, field: p.field || "", message: p.message || e.message || "", kind: e.kind }));
    }
    return rows;
  }

  function renderJob(job) {
    const out = $("#import-out");
    const report = job.report || {};
    const status = $("#imp-status", out);
    status.textContent = statusText(job.status);
    status.dataset.status = job.status;
    $("#imp-summary", out).textContent = [report.mode && `mode ${report.mode}`, report.dedup && `duplicates: ${report.dedup}`,
      job.created_at && `started ${job.created_at.replace("T", " ").slice(0, 19)}`].filter(Boolean).join(" · ");
    const progress = $("#imp-progress", out);
    const finished = job.status === "done" || job.status === "failed";
    if (job.total) { progress.max = job.total; progress.value = job.done; }
    else if (finished) { progress.max = Math.max(job.done, 1); progress.value = Math.max(job.done, 1); }
    else progress.removeAttribute("value");   // the number of items is known at the end
    $("#imp-line", out).textContent = finished
      ? `The import is ${statusText(job.status)}: ${plural(job.done, "item")} read.`
      : `The import is ${statusText(job.status)}: ${plural(job.done, "item")} read so far.`;
    $('[data-role="read"]', out).textContent = job.done;
    $('[data-role="stored"]', out).textContent = job.stored;
    $('[data-role="duplicates"]', out).textContent = job.duplicates;
    $('[data-role="failed"]', out).textContent = job.failed;

    const outcome = $("#imp-outcome", out);
    if (finished) {
      const allOrNothing = report.mode === "all-or-nothing" && report.committed === false && job.failed;
      const message = job.status === "failed" && report.error
        ? null
        : allOrNothing
          ? "Nothing was stored: an item failed and the import was all or nothing. Fix the items below, or import per item."
          : `${plural(job.stored, "design")} stored, ${plural(job.duplicates, "duplicate")} skipped, ${plural(job.failed, "item")} failed.`;
      fill(outcome,
        message ? h("div", { class: allOrNothing || (job.failed && !job.stored) ? "problem" : "success" }, h("p", {}, message)) : null,
        report.error ? problemBox({ problem: typeof report.error === "object" ? report.error : { detail: String(report.error) } }, "The import stopped") : null);
    } else outcome.replaceChildren();

    const rows = errorRows(report);
    const duplicates = (report.duplicates || []);
    const items = $("#imp-items", out);
    fill(items,
      rows.length ? h("div", { class: "detail-part" },
        h("h4", { id: "imp-errors-title" }, `Items that failed (${rows.length === job.failed ? rows.length : `${rows.length} problems`})`),
        h("div", { class: "table-region", role: "region", "aria-labelledby": "imp-errors-title", tabindex: "0" },
          h("table", { class: "small runs-table", id: "imp-error-table" },
            h("thead", {}, h("tr", {}, h("th", { scope: "col" }, "Position"), h("th", { scope: "col" }, "Field"), h("th", { scope: "col" }, "Message"))),
            h("tbody", {}, rows.map((r) => h("tr", { "data-position": r.position },
              h("td", { class: "mono" }, r.position), h("td", { class: "mono" }, r.field || "—"), h("td", {}, r.message))))))) : null,
      duplicates.length ? h("div", { class: "detail-part" },
        h("h4", { id: "imp-dups-title" }, `Items already in the catalogue (${duplicates.length})`),
        h("div", { class: "table-region", role: "region", "aria-labelledby": "imp-dups-title", tabindex: "0" },
          h("table", { class: "small runs-table" },
            h("thead", {}, h("tr", {}, h("th", { scope: "col" }, "Position"), h("th", { scope: "col" }, "Stored design (id)"))),
            h("tbody", {}, duplicates.map((d) => h("tr", {},
              h("td", { class: "mono" }, d.position), h("td", {}, foundLink(d.duplicate_of, d.duplicate_of)))))))) : null);
  }

  async function pollJob(seq) {
    const id = importState.id;
    try {
      const { data } = await api(`/jobs/${enc(id)}`);
      if (seq !== importState.seq) return;
      renderJob(data);
      if (data.status === "done" || data.status === "failed") {
        if (importState.watched && data.stored) refreshCatalogue();
        importState.watched = false;
        return;
      }
      importState.timer = setTimeout(() => pollJob(seq), POLL_MS);
    } catch (error) {
      if (seq !== importState.seq) return;
      if (error.status === 404 || error.status === 400) {
        fill($("#import-out"), h("h3", { id: "import-out-title", tabindex: "-1" }, "Import job"),
          problemBox(error, error.status === 404 ? "No such job" : "The job cannot be read"));
        return;
      }
      const line = $("#imp-line");
      if (line) line.textContent = `The job could not be read (${error.message}); trying again…`;
      importState.timer = setTimeout(() => pollJob(seq), 3 * POLL_MS);
    }
  }

  function openJob(id, focus) {
    clearTimeout(importState.timer);
    const seq = ++importState.seq;
    importState.id = id;
    importSkeleton(id);
    const title = $("#import-out-title");
    if (focus) title.focus({ preventScroll: true });
    pollJob(seq);
  }

  function closeJob() {
    clearTimeout(importState.timer);
    importState.seq++;
    if (importState.id === null) return;
    importState.id = null;
    fill($("#import-out"), h("h3", { id: "import-out-title", tabindex: "-1" }, "Import job"),
      h("p", { class: "empty" }, "Choose a file and start the import: its progress and the items that failed appear here."));
  }

  // --- synthesis ------------------------------------------------------------------------

  /** Each field of a synthesis request, by the control that shows its errors. */
  const SYNTHESIS_FIELDS = {
    "requirement.name": "syn-name",
    "requirement.dof": "syn-dof",
    "requirement.dom": "syn-dom",
    "requirement.motion": "syn-motion",
    "requirement.qualifier": "syn-qualifier",
    "requirement.architecture": "syn-architecture",
    "requirement.legs": "syn-legs",
    "requirement.identical_legs": "syn-identical",
    "requirement.leg_joints": "syn-leg-min",
    "requirement.leg_joints[0]": "syn-leg-min",
    "requirement.leg_joints[1]": "syn-leg-max",
    "requirement.joint_types": "syn-types",
    "requirement.actuators": "syn-actuators",
    "requirement.actuator_placement": "syn-placement",
    "requirement.parasitic_motion_allowed": "syn-parasitic",
    "requirement.size": "syn-size",
    method: "syn-method",
    seed: "syn-seed",
    evaluations: "syn-evaluations",
    budget: "syn-budget",
    store: "syn-store",
  };

  const runState = { id: null, seq: 0, timer: null, plotKey: "", plotUrl: null, watched: false, detailScroll: false };

  function buildSynthesis(root) {
    const examples = h("div", { class: "runs-examples", role: "group", "aria-labelledby": "syn-examples-label" },
      h("span", { id: "syn-examples-label", class: "hint" }, "Fill from an example:"),
      EXAMPLES.map((ex) => h("button", { type: "button", "data-example": ex.key, onclick: () => fillRequirement(ex.requirement) }, ex.label)));
    const types = h("fieldset", { class: "runs-types", id: "syn-types", "aria-describedby": "syn-types-error" },
      h("legend", {}, "Joint types"),
      h("div", { class: "types" }, JOINT_TYPES.map((t) => h("p", { class: "check" },
        h("input", { type: "checkbox", id: `syn-type-${t}`, name: "joint_types", value: t, checked: true }),
        h("label", { class: "check", for: `syn-type-${t}`, title: JOINT_NAMES[t] }, t, h("span", { class: "sr-only" }, ` (${JOINT_NAMES[t]})`))))),
      h("p", { class: "field-error", id: "syn-types-error", hidden: true }));
    const start = h("button", { type: "submit", class: "primary", id: "syn-start" }, "Start the run");
    const formEl = h("form", { class: "runs-form", id: "synthesis-form", novalidate: true, "aria-label": "Synthesis requirement" },
      examples,
      h("fieldset", {}, h("legend", {}, "Requirement"),
        h("div", { class: "runs-grid" },
          field("syn-name", "Name", h("input", { type: "text", autocomplete: "off", placeholder: "optional" }), { wide: true }),
          field("syn-dof", "DOF", numberInput({ min: "1", value: "3" })),
          field("syn-dom", "DOM", numberInput({ min: "1", max: "6", value: "3" })),
          field("syn-motion", "Motion", select(MOTIONS.map((m) => [m, m]))),
          field("syn-qualifier", "Qualifier", select([["", "none"], ...QUALIFIERS.map((q) => [q, q])])),
          field("syn-architecture", "Architecture", select([["parallel", "parallel"], ["serial", "serial"]])),
          field("syn-legs", "Legs", numberInput({ min: "1", placeholder: "any" })),
          field("syn-leg-min", "Joints per leg, least", numberInput({ min: "1", placeholder: "any" })),
          field("syn-leg-max", "Joints per leg, most", numberInput({ min: "1", placeholder: "any" })),
          field("syn-actuators", "Actuators", numberInput({ min: "1", placeholder: "any" })),
          field("syn-placement", "Actuator placement", select([["anywhere", "anywhere"], ["base", "at the base"]])),
          field("syn-size", "Size at most (m)", h("input", { type: "number", min: "0", step: "any", inputmode: "decimal", placeholder: "any" })),
          h("div", { class: "wide checks" },
            checkField("syn-identical", "Identical legs", {}),
            checkField("syn-parasitic", "Parasitic motion allowed", {}))),
        h("p", { class: "hint" }, "Joints per leg count one-freedom joints (a U counts 2, an S 3, a C 2)."),
        types),
      h("fieldset", {}, h("legend", {}, "Run"),
        h("div", { class: "runs-grid" },
          field("syn-method", "Method", select([["genetic", "genetic"], ["random", "random"]])),
          field("syn-seed", "Seed", numberInput({ min: "0", value: "0" })),
          field("syn-evaluations", "Evaluations", numberInput({ min: "1", value: "200" })),
          field("syn-budget", "Or a time budget", h("input", { type: "text", autocomplete: "off", spellcheck: "false", placeholder: "e.g. 90s, 10m" })),
          h("div", { class: "wide" }, checkField("syn-store", "Store the designs found in the catalogue", { checked: true }))),
        h("p", { class: "hint" }, "Give evaluations, a budget, or both: the run stops at the first reached.")),
      h("p", { class: "hint", "data-write-hint": "syn-start" }, "Checking whether writes need a key…"),
      h("div", { class: "buttons" }, start),
      h("div", { id: "syn-errors", role: "alert" }));
    const out = h("div", { class: "runs-out", id: "synthesis-out" },
      h("h3", { id: "synthesis-out-title", tabindex: "-1" }, "Synthesis run"),
      h("p", { class: "empty" }, "Start a run: its progress, convergence and the designs found appear here."));
    fill(root, h("div", { class: "runs" }, formEl, out));

    formEl.addEventListener("submit", async (event) => {
      event.preventDefault();
      clearErrors(formEl);
      const errors = $("#syn-errors");
      errors.replaceChildren();
      const { body, problems } = requestOfForm();
      if (problems.length) {
        showRequestErrors({ status: 400, problem: { title: "Check the form", errors: problems } });
        return;
      }
      setBusy(start, true);
      errors.replaceChildren(h("p", { class: "status", role: "status" }, "Starting the run…"));
      try {
        const { data } = await api("/synthesis", {
          method: "POST",
          headers: writeHeaders({ "content-type": "application/json", accept: "application/json" }),
          body: JSON.stringify(body),
        });
        errors.replaceChildren();
        runState.watched = true;
        location.hash = `#synthesis=run=${enc(data.id)}`;   // the view follows the run
      } catch (error) {
        showRequestErrors(error);
      } finally {
        setBusy(start, false);
      }
    });
  }

  function showRequestErrors(error) {
    const errors = $("#syn-errors");
    const list = (error.problem && error.problem.errors) || [];
    let first = null;
    for (const e of list) {
      const id = controlOf(SYNTHESIS_FIELDS, e.field);
      if (id && markError(id, e.message || "invalid")) first = first || id;
    }
    errors.replaceChildren(writeProblem(error, error.status === 400 || error.status === 422
      ? "The run was not started: check the fields marked" : "The run was not started"));
    const control = first && document.getElementById(first);
    if (control) {
      const target = control.tagName === "FIELDSET" ? control.querySelector("input") : control;
      target.focus();
    }
  }

  function intOf(id) {
    const input = document.getElementById(id);
    const text = input.value.trim();
    if (text === "") return input.validity && input.validity.badInput ? "" : undefined;
    const value = Number(text);
    return Number.isFinite(value) ? value : text;
  }

  /** The body of POST /synthesis from the form, and the problems found before sending it. */
  function requestOfForm() {
    const problems = [];
    const req = { format: "manipcat-requirement/1" };
    const name = $("#syn-name").value.trim();
    if (name) req.name = name;
    for (const [key, id] of [["dof", "syn-dof"], ["dom", "syn-dom"]]) {
      const value = intOf(id);
      if (value !== undefined) req[key] = value;
    }
    req.motion = $("#syn-motion").value;
    if ($("#syn-qualifier").value) req.qualifier = $("#syn-qualifier").value;
    req.architecture = $("#syn-architecture").value;
    const legs = intOf("syn-legs");
    if (legs !== undefined) req.legs = legs;
    req.identical_legs = $("#syn-identical").checked;
    const low = intOf("syn-leg-min");
    const high = intOf("syn-leg-max");
    if (low !== undefined && high !== undefined) req.leg_joints = [low, high];
    else if (low !== undefined) problems.push({ field: "requirement.leg_joints[1]", message: "give the most joints per leg too (or neither)" });
    else if (high !== undefined) problems.push({ field: "requirement.leg_joints[0]", message: "give the least joints per leg too (or neither)" });
    req.joint_types = JOINT_TYPES.filter((t) => $(`#syn-type-${t}`).checked);
    const actuators = intOf("syn-actuators");
    if (actuators !== undefined) req.actuators = actuators;
    req.actuator_placement = $("#syn-placement").value;
    req.parasitic_motion_allowed = $("#syn-parasitic").checked;
    const size = intOf("syn-size");
    if (size !== undefined) req.size = { max: size };
    const body = { requirement: req, method: $("#syn-method").value, store: $("#syn-store").checked };
    const seed = intOf("syn-seed");
    if (seed !== undefined) body.seed = seed;
    const evaluations = intOf("syn-evaluations");
    if (evaluations !== undefined) body.evaluations = evaluations;
    const budget = $("#syn-budget").value.trim();
    if (budget) body.budget = /^\d+(\.\d+)?$/.test(budget) ? Number(budget) : budget;
    return { body, problems };
  }

  /** Fill the requirement's fields (a requirement document's keys); the run's are kept. */
  function fillRequirement(req) {
    const form = $("#synthesis-form");
    clearErrors(form);
    $("#syn-errors").replaceChildren();
    const set = (id, value) => { $(`#${id}`).value = value === undefined || value === null ? "" : String(value); };
    set("syn-name", req.name);
    set("syn-dof", req.dof);
    set("syn-dom", req.dom);
    set("syn-motion", req.motion);
    set("syn-qualifier", req.qualifier || "");
    set("syn-architecture", req.architecture || "parallel");
    set("syn-legs", req.legs);
    const pair = Array.isArray(req.leg_joints) ? req.leg_joints : [];
    set("syn-leg-min", pair[0]);
    set("syn-leg-max", pair[1]);
    set("syn-actuators", req.actuators);
    set("syn-placement", req.actuator_placement || "anywhere");
    set("syn-size", req.size && req.size.max);
    $("#syn-identical").checked = Boolean(req.identical_legs);
    $("#syn-parasitic").checked = Boolean(req.parasitic_motion_allowed);
    const allowed = req.joint_types || JOINT_TYPES;
    for (const t of JOINT_TYPES) $(`#syn-type-${t}`).checked = allowed.includes(t);
  }

  function fillRun(run) {
    if (run.requirement) fillRequirement(run.requirement);
    if (run.method) $("#syn-method").value = run.method;
    if (run.seed !== undefined && run.seed !== null) $("#syn-seed").value = String(run.seed);
    $("#syn-evaluations").value = run.evaluations ? String(run.evaluations) : "";
    $("#syn-budget").value = run.budget ? String(run.budget) : "";
    $("#synthesis-form").scrollIntoView({ block: "start" });
    $("#syn-dof").focus({ preventScroll: true });
  }

  /** A short account of a run's requirement and settings. */
  function runSummary(run) {
    const req = run.requirement || {};
    const parts = [];
    if (req.motion) parts.push([req.motion, req.qualifier ? ` ${req.qualifier}` : ""].join(""));
    if (req.architecture) parts.push(`${req.architecture}${req.legs ? `, ${plural(req.legs, "leg")}` : ""}`);
    if (req.dof !== undefined) parts.push(`DOF ${req.dof}, DOM ${req.dom}`);
    const stop = [run.evaluations && plural(run.evaluations, "evaluation"), run.budget && `budget ${run.budget} s`].filter(Boolean).join(", ");
    if (run.method) parts.push(`${run.method}, seed ${run.seed ?? 0}${stop ? `, ${stop}` : ""}`);
    return parts.join(" · ");
  }

  function runSkeleton(id) {
    const out = $("#synthesis-out");
    const base = `/synthesis/${enc(id)}/report`;
    fill(out,
      h("div", { class: "runs-head" },
        h("h3", { id: "synthesis-out-title", tabindex: "-1" }, "Synthesis run ", h("span", { class: "mono" }, id)),
        h("span", { class: "badge", id: "syn-status", "data-status": "" }, "loading")),
      h("p", { class: "sub", id: "syn-summary" }),
      h("progress", { class: "runs-progress", id: "syn-progress", max: "1", value: "0", "aria-label": "Designs evaluated" }),
      h("p", { class: "status", id: "syn-line", role: "status", "aria-live": "polite" }, "Reading the run…"),
      h("dl", { class: "runs-figures" },
        figure("Evaluated", "—", "evaluated"), figure("Classes found", "—", "classes"),
        figure("Best distance", "—", "best"), figure("Valid", "—", "valid"), figure("Seconds", "—", "seconds")),
      h("figure", { class: "diagram runs-plot", id: "syn-plot" },
        h("p", { class: "hint", id: "syn-plot-empty" }, "The convergence plot appears after the first batch."),
        h("img", { id: "syn-plot-img", alt: "", hidden: true, width: "640", height: "320" }),
        h("figcaption", {}, "Convergence: the best distance to the requirement (0: met) and the classes found, by designs evaluated.",
          h("details", { id: "syn-points" }, h("summary", {}, "The points"), h("div", { id: "syn-points-body" })))),
      h("div", { id: "syn-outcome" }),
      h("div", { id: "syn-found" }),
      h("p", { class: "runs-links" }, "Report: ",
        h("a", { href: base, id: "syn-report-html" }, "HTML"), " · ",
        h("a", { href: `${base}?format=md` }, "Markdown"), " · ",
        h("a", { href: `${base}?format=json` }, "JSON"), " · ",
        h("a", { href: `${base}?format=svg` }, "plot (SVG)"), " · ",
        h("button", { type: "button", class: "link", id: "syn-copy", disabled: true }, "Copy this run into the form")));
  }

  async function refreshPlot(id, seq, points) {
    const key = JSON.stringify(points[points.length - 1] || null) + points.length;
    if (key === runState.plotKey) return;
    runState.plotKey = key;
    const img = $("#syn-plot-img");
    if (!points.length) { img.hidden = true; $("#syn-plot-empty").hidden = false; return; }
    try {
      const response = await fetch(`/synthesis/${enc(id)}/report?format=svg`, { headers: { accept: "image/svg+xml" } });
      if (!response.ok) throw new Error(`HTTP ${response.status}`);
      const blob = new Blob([await response.text()], { type: "image/svg+xml" });
      if (seq !== runState.seq) return;
      if (runState.plotUrl) URL.revokeObjectURL(runState.plotUrl);
      runState.plotUrl = URL.createObjectURL(blob);
      img.src = runState.plotUrl;
      const [evaluated, best, classes] = points[points.length - 1];
      img.alt = `Convergence after ${plural(evaluated, "evaluation")}: best distance ${number(best)}, ${plural(classes, "class", "classes")} found.`;
      img.hidden = false;
      $("#syn-plot-empty").hidden = true;
    } catch (exc) {
      runState.plotKey = "";
      $("#syn-plot-empty").textContent = "The plot could not be drawn; the points are below.";
      $("#syn-plot-empty").hidden = false;
    }
    fill($("#syn-points-body"), h("div", { class: "scroll" }, h("table", { class: "small runs-table" },
      h("thead", {}, h("tr", {}, h("th", { scope: "col", class: "num" }, "Evaluated"), h("th", { scope: "col", class: "num" }, "Best distance"), h("th", { scope: "col", class: "num" }, "Classes"))),
      h("tbody", {}, points.map(([e, b, c]) => h("tr", {}, h("td", { class: "num" }, e), h("td", { class: "num" }, number(b)), h("td", { class: "num" }, c)))))));
  }

  function renderRun(job, seq) {
    const out = $("#synthesis-out");
    const report = job.report || {};
    const status = $("#syn-status", out);
    status.textContent = statusText(job.status);
    status.dataset.status = job.status;
    if (report.requirement) {
      $("#syn-summary", out).textContent = runSummary(report);
      const copy = $("#syn-copy", out);
      copy.disabled = false;
      copy.onclick = () => fillRun(report);
    }
    const total = job.total || report.evaluations || 0;
    const progress = $("#syn-progress", out);
    if (total) { progress.max = total; progress.value = Math.min(job.evaluated, total); }
    else if (job.status === "done") { progress.max = 1; progress.value = 1; }
    else progress.removeAttribute("value");   // a run with a time budget alone
    const of = total ? ` of ${total}` : "";
    const line = {
      queued: "Waiting for a free worker…",
      running: `Running: ${job.evaluated}${of} designs evaluated.`,
      done: `Done: ${job.evaluated}${of} designs evaluated in ${number(job.seconds, 1)} s.`,
      failed: `Failed after ${job.evaluated}${of} designs evaluated.`,
    }[job.status] || `Status ${job.status}.`;
    $("#syn-line", out).textContent = line;
    $('[data-role="evaluated"]', out).textContent = `${job.evaluated}${of}`;
    $('[data-role="classes"]', out).textContent = job.classes;
    $('[data-role="best"]', out).textContent = number(job.best_distance);
    $('[data-role="valid"]', out).textContent = job.valid;
    $('[data-role="seconds"]', out).textContent = number(job.seconds, 1);
    refreshPlot(job.id, seq, Array.isArray(report.convergence) ? report.convergence : []);
    if (job.status === "done") {
      const met = job.best_distance === 0;
      fill($("#syn-outcome", out), h("div", { class: met ? "success" : "problem" }, h("p", {},
        `${plural(job.classes, "class", "classes")} of design found; best distance ${number(job.best_distance)}`,
        met ? " (the requirement is met)." : " (no design met the requirement: a distance of 0 would).",
        job.stored || job.duplicates ? ` ${plural(job.stored, "new design")} stored, ${plural(job.duplicates, "class", "classes")} already in the catalogue.` : "")));
    } else if (job.status === "failed") {
      const reason = report.error;
      fill($("#syn-outcome", out), problemBox({ problem: typeof reason === "object" && reason ? reason : { detail: reason ? String(reason) : "The run stopped." } }, "The run failed"));
    }
  }

  function foundLink(id, name) {
    return h("a", { href: `#design=${enc(id)}`, "data-id": id, onclick: () => { runState.detailScroll = true; } }, name);
  }

  async function renderFound(job, seq) {
    const box = $("#syn-found");
    const found = (job.report && job.report.found) || [];
    if (!found.length) {
      fill(box, h("p", {}, "No class of design met the requirement's composition in this run."));
      return;
    }
    fill(box, h("p", { class: "status" }, "Listing the designs found…"));
    const names = new Map();
    try {
      let cursor = null;
      do {
        const params = new URLSearchParams({ limit: "1000" });
        if (cursor) params.set("cursor", cursor);
        const { data } = await api(`/synthesis/${enc(job.id)}/designs?${params}`);
        for (const d of data.items) names.set(d.id, d);
        cursor = data.next_cursor;
      } while (cursor);
    } catch (error) {
      if (seq !== runState.seq) return;
      box.replaceChildren(problemBox(error, "The designs found could not be listed"));
      return;
    }
    if (seq !== runState.seq) return;
    const stored = found.filter((f) => f.design_id).length;
    fill(box, h("div", { class: "detail-part" },
      h("h4", { id: "syn-found-title" }, `Designs found (${found.length})`),
      h("p", { class: "hint" }, stored
        ? "One design a class, in the order found (the evaluation that found it); each opens in the catalogue."
        : "The run did not store its designs: they are not in the catalogue."),
      h("div", { class: "table-region", role: "region", "aria-labelledby": "syn-found-title", tabindex: "0" },
        h("table", { class: "small runs-table", id: "syn-found-table" },
          h("thead", {}, h("tr", {},
            h("th", { scope: "col" }, "Design"), h("th", { scope: "col", class: "col-narrow" }, "Notation"), h("th", { scope: "col" }, "Motion"),
            h("th", { scope: "col", class: "num col-narrow" }, "DOF"), h("th", { scope: "col", class: "num" }, "Evaluation"),
            h("th", { scope: "col" }, "Catalogue"))),
          h("tbody", {}, found.map((f) => {
            const a = f.analysis || {};
            const row = f.design_id ? names.get(f.design_id) : null;
            const label = (row && row.name) || f.name || f.topology_key;
            return h("tr", { "data-id": f.design_id || "" },
              h("th", { scope: "row" }, f.design_id ? foundLink(f.design_id, label) : label),
              h("td", { class: "col-narrow" }, notation((row && row.notation) || a.notation || "")),
              h("td", { class: "motion" }, (row && row.motion) || a.motion || "—"),
              h("td", { class: "num col-narrow" }, (row && row.dof) ?? a.dof ?? "—"),
              h("td", { class: "num" }, f.evaluation ?? "—"),
              h("td", {}, f.design_id ? (f.new ? "new" : "already there") : "not stored"));
          }))))));
  }

  async function pollRun(seq) {
    const id = runState.id;
    try {
      const { data } = await api(`/synthesis/${enc(id)}`);
      if (seq !== runState.seq) return;
      renderRun(data, seq);
      if (data.status === "done" || data.status === "failed") {
        if (data.status === "done") await renderFound(data, seq);
        if (seq !== runState.seq) return;
        if (runState.watched && data.stored) refreshCatalogue();
        runState.watched = false;
        return;
      }
      runState.timer = setTimeout(() => pollRun(seq), POLL_MS);
    } catch (error) {
      if (seq !== runState.seq) return;
      if (error.status === 404 || error.status === 400) {
        fill($("#synthesis-out"), h("h3", { id: "synthesis-out-title", tabindex: "-1" }, "Synthesis run"),
          problemBox(error, error.status === 404 ? "No such synthesis run" : "The run cannot be read"));
        return;
      }
      const line = $("#syn-line");
      if (line) line.textContent = `The run could not be read (${error.message}); trying again…`;
      runState.timer = setTimeout(() => pollRun(seq), 3 * POLL_MS);
    }
  }

  function openRun(id, focus) {
    clearTimeout(runState.timer);
    const seq = ++runState.seq;
    runState.id = id;
    runState.plotKey = "";
    runSkeleton(id);
    if (focus) $("#synthesis-out-title").focus({ preventScroll: true });
    pollRun(seq);
  }

  function closeRun() {
    clearTimeout(runState.timer);
    runState.seq++;
    if (runState.id === null) return;
    runState.id = null;
    fill($("#synthesis-out"), h("h3", { id: "synthesis-out-title", tabindex: "-1" }, "Synthesis run"),
      h("p", { class: "empty" }, "Start a run: its progress, convergence and the designs found appear here."));
  }

  // --- views ----------------------------------------------------------------------------

  const importRoot = document.getElementById("import-view");
  const synthesisRoot = document.getElementById("synthesis-view");
  if (!importRoot || !synthesisRoot) return;
  buildImport(importRoot);
  buildSynthesis(synthesisRoot);
  fillRequirement(EXAMPLES[2].requirement);

  page.views.import = (params, { focus = true } = {}) => {
    const job = params.get("job");
    if (job) {
      showOutput("import", "import-out");
      openJob(job, focus);
    } else {
      closeJob();
      showSection("import", focus);
    }
  };
  page.views.synthesis = (params, { focus = true } = {}) => {
    const run = params.get("run");
    if (run) {
      showOutput("synthesis", "synthesis-out");
      openRun(run, focus);
    } else {
      closeRun();
      showSection("synthesis", focus);
    }
  };

  // a found design opens in the catalogue's detail panel: bring it into view
  window.addEventListener("hashchange", () => {
    if (!runState.detailScroll) return;
    runState.detailScroll = false;
    const detail = document.getElementById("detail");
    if (detail && location.hash.startsWith("#design=")) detail.scrollIntoView({ block: "start" });
  });

  const key = keyInput();
  if (key) key.addEventListener("input", () => { key.removeAttribute("aria-invalid"); updateWriteHints(); });
  probeWrites();
  page.route();
})();
