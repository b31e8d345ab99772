// Drives Debian's chromium (no browser download) with puppeteer-core for tests/test_foxglove_app.py.
// One JSON command a line on stdin, one JSON answer a line on stdout:
//   {"op": "goto", "url": U}            -> {"ok": true}          load U, wait for the app to boot
//   {"op": "text"}                      -> {"text": innerText of the page, "inputs": the values of its inputs}
//   {"op": "canvases"}                  -> {"canvases": [{x, y, width, height}, ...]} of every visible canvas
//   {"op": "shot", "path": P}           -> {"ok": true}          a PNG of the viewport at P
//   {"op": "click", "x": X, "y": Y}     -> {"ok": true}
//   {"op": "press", "text": T}          -> {"pressed": n}        clicks each element whose own text is T
//   {"op": "seek", "fraction": F}       -> {"ok": true}          clicks the playback bar at F of its width
//   {"op": "quit"}                      -> {"ok": true}          closes the browser
// Every answer has "errors": the page errors seen since the last answer. A failure answers {"error": "..."}.
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import readline from "node:readline";
import puppeteer from "puppeteer-core";

const profile = fs.mkdtempSync(path.join(os.tmpdir(), "fggrl-chromium-"));
const browser = await puppeteer.launch({
  executablePath: process.env.FGGRL_CHROMIUM || "/usr/bin/chromium",
  headless: true,
  userDataDir: profile,
  args: [
    "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
    // nothing leaves the machine: every host but the loopback one fails at once
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
  ],
  defaultViewport: { width: 1280, height: 900 },
  protocolTimeout: 120000,
});
const page = await browser.newPage();
let errors = [];
page.on("pageerror", (e) => errors.push(String(e.message || e)));

const commands = {
  async goto({ url }) {
    await page.goto(url, { waitUntil: "load", timeout: 90000 });
    await page.waitForFunction("self.fggrlBooted || self.fggrlBootError", { timeout: 90000 });
    const bootError = await page.evaluate("self.fggrlBootError");
    if (bootError) throw new Error(`the app did not boot: ${bootError}`);
    return { ok: true };
  },
  text: async () => page.evaluate(() => ({
    text: document.body.innerText, inputs: [...document.querySelectorAll("input")].map((e) => e.value),
  })),
  canvases: async () => ({
    canvases: await page.evaluate(() => [...document.querySelectorAll("canvas")]
      .map((c) => c.getBoundingClientRect()).filter((r) => r.width > 0 && r.height > 0)
      .map((r) => ({ x: r.x, y: r.y, width: r.width, height: r.height }))),
  }),
  async shot({ path: file }) {
    await page.screenshot({ path: file });
    return { ok: true };
  },
  async click({ x, y }) {
    await page.mouse.click(x, y);
    return { ok: true };
  },
  async seek({ fraction }) {
    const bar = await page.$("[class*='Slider-root']");
    if (!bar) throw new Error("no playback bar on the page");
    const box = await bar.boundingBox();
    await page.mouse.click(box.x + fraction * box.width, box.y + box.height / 2);
    return { ok: true };
  },
  press: async ({ text }) => ({
    pressed: await page.evaluate((text) => {
      const hits = [...document.querySelectorAll("button, [role=tab], a, span, div")]
        .filter((e) => e.childElementCount === 0 && e.textContent.trim() === text);
      hits.forEach((e) => e.click());
      return hits.length;
    }, text),
  }),
};

const lines = readline.createInterface({ input: process.stdin });
for await (const line of lines) {
  const command = JSON.parse(line);
  if (command.op === "quit") break;
  let answer;
  try {
    answer = await commands[command.op](command);
  } catch (e) {
    answer = { error: String(e.message || e) };
  }
  answer.errors = errors;
  errors = [];
  process.stdout.write(JSON.stringify(answer) + "\n");
}
// chromium can take long to close on a loaded machine: it is given 5 s, then killed
await Promise.race([browser.close(), new Promise((resolve) => setTimeout(resolve, 5000))]);
browser.process()?.kill("SIGKILL");
fs.rmSync(profile, { recursive: true, force: true });
process.stdout.write(JSON.stringify({ ok: true }) + "\n", () => process.exit(0));  // stdin would keep node up
