// Feedback on long work in the viewer: a DEM upload streamed from disk shows its
// progress (throttled through the DevTools protocol so that a 37 MB file takes
// seconds on loopback), a canceled upload leaves no terrain, a refused one names
// the server's reason beside the control; and a job's event stream that breaks
// (a reset connection, a 503 with Retry-After, a stream that ends early) is
// reconnected with Last-Event-ID and still reaches the final state.
import { mkdtempSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

// An ESRI ASCII grid of n x n cells of 6 bytes: 2500 make 37.5 MB.
function bigDem(dir, n) {
  const row = Array.from({ length: n }, (_, i) => (100 + (i % 50)).toFixed(1)).join(" ") + "\n";
  const path = join(dir, `big-${n}.asc`);
  writeFileSync(path, `ncols ${n}\nnrows ${n}\nxllcorner 0\nyllcorner 0\ncellsize 30\n` + row.repeat(n));
  return path;
}

async function terrainIds(base) {
  const list = await (await fetch(`${base}/v1/terrains`)).json();
  return list.terrains.map((t) => t.id).sort().join(",");
}

// A page on the viewer whose upload bar's values and job status texts are recorded.
async function recordedPage(browser, base) {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1800 } });
  const errors = [];
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(base + "/", { waitUntil: "load" });
  await page.waitForFunction(() => document.querySelectorAll("#terrain-select option").length > 0, null, { timeout: 20000 });
  await page.evaluate(() => {
    window.__bar = [];
    window.__statuses = [];
    const bar = document.getElementById("upload-progress");
    new MutationObserver(() => window.__bar.push(Number(bar.value))).observe(bar, { attributes: true });
    const status = document.getElementById("job-status");
    new MutationObserver(() => window.__statuses.push(status.textContent))
      .observe(status, { childList: true, characterData: true, subtree: true });
  });
  return { page, errors };
}

async function throttle(page, bytesPerSecond) {
  const cdp = await page.context().newCDPSession(page);
  await cdp.send("Network.enable");
  await cdp.send("Network.emulateNetworkConditions",
    { offline: false, latency: 0, downloadThroughput: -1, uploadThroughput: bytesPerSecond });
  return cdp;
}

export async function uploadChecks(browser, check, base) {
  const dir = mkdtempSync(join(tmpdir(), "uav-upload-"));
  const big = bigDem(dir, 2500);
  const before = await terrainIds(base);
  const { page, errors } = await recordedPage(browser, base);
  const cdp = await throttle(page, 12e6);
  // The whole upload: the bar moves through many values, then the terrain is shown.
  await page.setInputFiles("#terrain-file", big);
  await page.waitForFunction(() => document.getElementById("terrain-info").textContent.includes("2500 x 2500"),
    null, { timeout: 60000 });
  const values = await page.evaluate(() => window.__bar);
  const inside = new Set(values.filter((v) => v > 0 && v < 1).map((v) => v.toFixed(3)));
  check(inside.size >= 5, `the upload bar moved through ${inside.size} values between 0 and 1`);
  check(values.every((v, i) => i === 0 || v === 0 || v >= values[i - 1]), "the upload bar never goes back");
  check(await page.locator("#upload-box").isHidden(), "the upload bar is hidden once the upload is done");
  const uploaded = await page.locator("#terrain-select").inputValue();
  check((await terrainIds(base)).includes(uploaded), `the uploaded terrain ${uploaded} is listed`);
  await fetch(`${base}/v1/terrains/${encodeURIComponent(uploaded)}`, { method: "DELETE" });
  // Canceled part-way: no terrain is left behind.
  await cdp.send("Network.emulateNetworkConditions",
    { offline: false, latency: 0, downloadThroughput: -1, uploadThroughput: 4e6 });
  await page.evaluate(() => { window.__bar = []; });
  await page.setInputFiles("#terrain-file", big);
  await page.waitForFunction(() => document.getElementById("upload-progress").value > 0.1, null, { timeout: 30000 });
  check(await page.locator("#upload-cancel").isVisible(), "the cancel button shows while uploading");
  await page.click("#upload-cancel");
  await page.waitForFunction(() => /canceled/.test(document.getElementById("upload-status").textContent),
    null, { timeout: 10000 });
  let after = await terrainIds(base);
  for (let i = 0; i < 20 && after !== before; i++) {
    await new Promise((r) => setTimeout(r, 250));
    after = await terrainIds(base);
  }
  check(after === before, `a canceled upload leaves the terrains as they were (${before} / ${after})`);
  await cdp.send("Network.emulateNetworkConditions",
    { offline: false, latency: 0, downloadThroughput: -1, uploadThroughput: -1 });
  // Refused: the server's reason is shown beside the control.
  const bad = join(dir, "broken.asc");
  const bytes = "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 30\n1 2\nx y\n";
  writeFileSync(bad, bytes);
  const answer = await fetch(`${base}/v1/terrains`,
    { method: "POST", headers: { "content-type": "application/octet-stream" }, body: bytes });
  const problem = await answer.json();
  await page.setInputFiles("#terrain-file", bad);
  await page.waitForFunction(() => /refused/.test(document.getElementById("upload-status").textContent),
    null, { timeout: 10000 });
  const said = await page.locator("#upload-status").textContent();
  check(answer.status === 422 && said.includes(problem.title) && said.includes(problem.detail),
    `a refused upload (${answer.status}) names the reason beside the control: ${said}`);
  check(await page.locator("#upload-status").evaluate((e) => e.classList.contains("error")), "the refusal shows as an error");
  check(await terrainIds(base) === before, "a refused upload adds no terrain");
  const other = errors.filter((e) => !/status of 422/.test(e));
  check(other.length === 0, `no console errors around the uploads but the refusal (${other.join(" | ")})`);
  await page.close();
}

export async function reconnectChecks(browser, check, base) {
  const { page, errors } = await recordedPage(browser, base);
  const calls = [];
  await page.route(/\/v1\/jobs\/[^/?]+\/events$/, async (route) => {
    const n = calls.length;
    calls.push({ at: Date.now(), lastId: route.request().headers()["last-event-id"] || null });
    if (n === 0) return route.abort("connectionreset");
    if (n === 1) {
      return route.fulfill({ status: 503, headers: { "retry-after": "1", "content-type": "application/problem+json" },
        body: JSON.stringify({ status: 503, title: "Service Unavailable", detail: "try again" }) });
    }
    if (n === 2) {
      // A stream that ends before the job's final event, as a proxy cutting it would.
      const body = "retry: 300\n\nid: 1\nevent: status\ndata: {\"status\":\"running\",\"error\":null}\n\n";
      return route.fulfill({ status: 200, headers: { "content-type": "text/event-stream" }, body });
    }
    return route.continue();
  });
  await page.selectOption("#example-select", "paper-mission");
  await page.waitForFunction(() => document.getElementById("mission-json").value.includes("uav"), null, { timeout: 10000 });
  await page.fill("#p-runs", "2");
  await page.fill("#p-iterations", "20");
  await page.click("#submit");
  await page.waitForFunction(() => document.getElementById("coordination-state").dataset.state !== "", null, { timeout: 60000 });
  const statuses = await page.evaluate(() => window.__statuses);
  check(statuses.some((s) => s.endsWith("reconnecting…")), `the job status said it was reconnecting (${[...new Set(statuses)].join(" / ")})`);
  check(/succeeded$/.test(await page.locator("#job-status").textContent()), "the job still reaches its final state");
  check(calls.length >= 4, `the events were asked for again after each break (${calls.length} requests)`);
  check(calls.length >= 3 && calls[2].at - calls[1].at >= 900, `a 503's Retry-After of 1 s is waited (${calls.length >= 3 ? calls[2].at - calls[1].at : "-"} ms)`);
  check(calls[0].lastId === null && calls.length >= 4 && calls[3].lastId === "1",
    `Last-Event-ID is the last id seen (${calls.map((c) => c.lastId).join(", ")})`);
  check(await page.locator("#map").getAttribute("data-track-count") === "1", "the result is drawn");
  const other = errors.filter((e) => !/status of 503|ERR_CONNECTION_RESET/.test(e));
  check(other.length === 0, `no console errors but the broken streams (${other.join(" | ")})`);
  await page.close();
}
