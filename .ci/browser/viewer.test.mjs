// Browser test of the viewer at `/` against a running server (URL in $BASE_URL):
// open the page, load the three-UAV sequential example, plan it, wait for the
// tracks, and assert on the page state; save a screenshot ($SCREENSHOT); then
// upload a DEM with its position on Earth.
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

const base = process.env.BASE_URL || "http://127.0.0.1:8080";
const shot = process.env.SCREENSHOT || "viewer.png";
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
let failures = 0;
let passes = 0;
const check = (ok, what) => {
  console.log(`${ok ? "ok" : "FAILED"} - ${what}`);
  if (ok) passes++; else failures++;
};
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1800 } });
  const consoleErrors = [];
  page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(m.text()); });
  page.on("pageerror", (e) => consoleErrors.push(String(e)));
  await page.goto(base + "/", { waitUntil: "load" });
  await page.waitForFunction(() => document.querySelectorAll("#terrain-select option").length > 0, null, { timeout: 20000 });
  check(await page.locator("#terrain-select").inputValue() === "demo", "the demo terrain is selected");
  await page.waitForSelector("#map .main-svg", { timeout: 20000 });
  await page.selectOption("#example-select", "paper-3uav-sequential");
  await page.waitForFunction(() => document.getElementById("mission-json").value.includes("uav-3"), null, { timeout: 10000 });
  await page.click("#submit");
  await page.waitForFunction(() => document.getElementById("coordination-state").dataset.state !== "", null, { timeout: 60000 });
  const stateLabel = await page.locator("#coordination-state").textContent();
  check(stateLabel === "sequential", `coordination state label is "sequential" (got "${stateLabel}")`);
  const tracks = await page.locator("#map").getAttribute("data-track-count");
  check(tracks === "3", `three tracks drawn (got ${tracks})`);
  const drawn = await page.evaluate(() => document.getElementById("map").data.filter((t) => t.meta === "track").length);
  check(drawn === 3, `the map holds three track traces (got ${drawn})`);
  check(await page.locator("#constraint-table tr").count() > 3, "the constraint report is shown");
  check(await page.locator("#cost-table tr").count() === 4, "the cost table has one row per UAV");
  check((await page.locator("#progress").evaluate((p) => p.value)) === 1, "the progress bar is full");
  check(/job=/.test(page.url()), "the URL links the job");
  await page.screenshot({ path: shot, fullPage: true });
  // Upload a projected DEM with its position on Earth.
  await page.click("#upload-position summary");
  await page.fill("#upload-lat", "36.68038");
  await page.fill("#upload-lon", "-88.11921");
  const dem = fileURLToPath(new URL("../../tests/fixtures/dem/ridge-utm.asc", import.meta.url));
  await page.setInputFiles("#terrain-file", dem);
  await page.waitForFunction(() => document.getElementById("terrain-info").textContent.includes("73 x 51"), null, { timeout: 20000 });
  const info = await page.locator("#terrain-info").textContent();
  check(info.includes("at 36.68038, -88.11921"), `the uploaded terrain has its position (${info})`);
  check(consoleErrors.length === 0, `no console errors (${consoleErrors.join(" | ")})`);
} finally {
  await browser.close();
}
console.log(`${passes} passed, ${failures} failed`);
process.exit(failures === 0 ? 0 : 1);
