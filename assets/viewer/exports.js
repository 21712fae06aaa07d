// uav-planner viewer: download buttons for every export of a finished job. Each
// file is fetched with the API key (a plain link would be refused with --api-key)
// and saved from a blob. A plan whose constraint report is not ok is refused by
// the server (409 constraint_violation); the page then offers it with ?force=true.
"use strict";

// The job-wide exports: [path under /v1/jobs/{id}, file name, needs a position on Earth].
const JOB_EXPORTS = [
  ["/render.svg", "render.svg", false], ["/render.png", "render.png", false],
  ["/tracks.geojson", "tracks.geojson", true], ["/tracks.kml", "tracks.kml", true],
  ["/tracks.planar.json", "tracks.planar.json", false],
  ["/layers/fused.asc", "fused.asc", false], ["/layers/surface.asc", "surface.asc", false],
  ["/layers/threat.asc", "threat.asc", false],
];
// Per UAV: [path under /v1/jobs/{id}/uavs/{uav}, file name suffix].
const UAV_EXPORTS = [["/mission.plan", "mission.plan"], ["/mission.waypoints", "mission.waypoints"]];

// Saves `blob` as `name` through a temporary link.
function saveBlob(blob, name) {
  const url = URL.createObjectURL(blob);
  const a = el("a", null, { href: url, download: name });
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

// Fetches one export and saves it; a refusal is shown under the buttons (with a
// "download anyway" button for a plan that breaks its constraints).
async function download(path, name, button) {
  const note = $("download-status");
  note.replaceChildren();
  button.disabled = true;
  try {
    const res = await keyedFetch(path);
    if (res.ok) {
      saveBlob(await res.blob(), name);
      note.textContent = `saved ${name}`;
      return;
    }
    const type = res.headers.get("content-type") || "";
    const problem = type.includes("json") ? await res.json() : { title: `${res.status}`, detail: await res.text() };
    note.append(el("span", `${name}: ${problem.title}: ${problem.detail}`, { class: "error" }));
    if (problem.code === "constraint_violation" && !path.includes("force=")) {
      const again = el("button", "download anyway", { type: "button" });
      again.addEventListener("click", () => download(`${path}?force=true`, name, again));
      note.append(" ", again);
    }
  } catch (e) {
    note.append(el("span", `${name}: ${e.message || e}`, { class: "error" }));
  } finally {
    button.disabled = false;
  }
}

function downloadButton(path, name, label, disabledWhy) {
  const b = el("button", label, { type: "button", "data-file": name });
  if (disabledWhy) {
    b.disabled = true;
    b.title = disabledWhy;
  } else {
    b.addEventListener("click", () => download(path, name, b));
  }
  return b;
}

// The buttons of a finished job (none while it runs or when it failed).
function drawDownloads(job, result) {
  const box = $("download-buttons");
  box.replaceChildren();
  $("download-status").replaceChildren();
  $("downloads").hidden = !result;
  if (!result) return;
  const placed = state.terrain && state.terrain.position;
  const why = placed ? "" : "the terrain has no position on Earth (upload it with its CRS or lat/lon)";
  const files = el("div", null, { class: "row" });
  for (const [rest, name, geo] of JOB_EXPORTS) files.append(downloadButton(jobPath(job, rest), name, name, geo && why));
  box.append(files);
  for (const t of result.tracks) {
    const row = el("div", null, { class: "row" });
    row.append(el("span", t.uav_id, { class: "uav-name" }));
    for (const [rest, suffix] of UAV_EXPORTS) {
      const path = jobPath(job, `/uavs/${encodeURIComponent(t.uav_id)}${rest}`);
      row.append(downloadButton(path, `${safeName(t.uav_id)}.${suffix}`, suffix, why));
    }
    box.append(row);
  }
}

// A file name from a UAV id (anything but letters, digits, '-', '_' becomes '_').
function safeName(id) {
  return String(id).replace(/[^A-Za-z0-9_-]/g, "_").slice(0, 64) || "uav";
}
