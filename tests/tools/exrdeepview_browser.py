"""exrdeepview's page in headless Chromium (run by test_exrdeepview_browser.sh).

Arguments: URL, exrdeepinfo --pixel 96,34 --json of intersection.exr, scratch folder, chromium,
chromedriver. Exits non-zero with the failed checks listed.
"""
import json
import sys
import time

import OpenImageIO as oiio
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select, WebDriverWait

url, pixel_json, scratch, chromium, chromedriver = sys.argv[1:6]
expected = json.load(open(pixel_json))
failures = []


def check(what, ok, detail=""):
    print(("ok: " if ok else "FAIL: ") + what + ("" if ok else "  " + str(detail)))
    if not ok:
        failures.append(what)


def close(a, b, tol=2e-6):
    if a is None or b is None:
        return a is b
    return abs(float(a) - float(b)) <= tol * max(1.0, abs(float(b)))


options = webdriver.ChromeOptions()
options.binary_location = chromium
for arg in ["--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1500,1000",
            "--no-proxy-server", "--disable-extensions", "--use-gl=swiftshader",
            "--enable-unsafe-swiftshader"]:
    options.add_argument(arg)
driver = webdriver.Chrome(service=Service(chromedriver), options=options)
wait = WebDriverWait(driver, 20)
by_id = lambda i: driver.find_element(By.ID, i)


def click_pixel(img_id, x, y, width, height):
    img = by_id(img_id)
    w, h = img.size["width"], img.size["height"]
    ActionChains(driver).move_to_element_with_offset(
        img, int((x + 0.5) * w / width - w / 2), int((y + 0.5) * h / height - h / 2)).click().perform()
    wait.until(lambda d: d.find_element(By.TAG_NAME, "body").get_attribute("data-pinned") == f"{x},{y}")
    time.sleep(0.3)


def table(table_id):
    # Read in one script: the page rebuilds the table after every change.
    return driver.execute_script("""
        return [...document.querySelectorAll('#' + arguments[0] + ' tbody tr')].map(tr =>
            Object.fromEntries([...tr.querySelectorAll('td[data-key]')].map(td => [td.dataset.key, td.textContent])));""",
        table_id)


def shown(flat_id, kind="shown"):
    div = driver.find_element(By.CSS_SELECTOR, f"#{flat_id} div[data-kind={kind}]")
    return {k[2:]: (None if v == "inf" else float(v)) for k, v in driver.execute_script(
        "return Object.assign({}, arguments[0].dataset)", div).items() if k.startswith("ch")}


def image_pixel(img_id, x, y):
    return driver.execute_script("""
        const img = document.getElementById(arguments[0]);
        const c = document.createElement('canvas'); c.width = img.naturalWidth; c.height = img.naturalHeight;
        const g = c.getContext('2d'); g.drawImage(img, 0, 0);
        return Array.from(g.getImageData(arguments[1], arguments[2], 1, 1).data);""", img_id, x, y)


def wait_images():
    time.sleep(0.5)
    wait.until(lambda d: d.execute_script(
        "return [...document.querySelectorAll('#images img')].every(i => i.closest('[hidden]') || i.complete)"))


def screenshot(name):
    path = f"{scratch}/{name}.png"
    driver.save_screenshot(path)
    buf = oiio.ImageBuf(path)
    stats = oiio.ImageBufAlgo.computePixelStats(buf)
    pixels = buf.get_pixels(oiio.UINT8)
    colours = len({tuple(p) for p in pixels.reshape(-1, pixels.shape[-1])[::7].tolist()})
    spread = max(stats.stddev[:3])
    check(f"screenshot {name} is not blank ({colours} colours, stddev {spread:.3f})",
          colours > 30 and spread > 0.03, (colours, spread))


try:
    driver.get(url)
    wait.until(lambda d: d.find_element(By.TAG_NAME, "body").get_attribute("data-ready") == "1")
    check("page loads with no error", by_id("errors").text == "", by_id("errors").text)
    wait_images()
    screenshot("inspector-flat")

    # A pixel where the box and the sphere interpenetrate.
    click_pixel("image-a", 96, 34, 160, 120)
    check("pixel title", by_id("pixel-title").text.startswith("pixel (96, 34): 3 samples"), by_id("pixel-title").text)
    rows = table("samples-a")
    check("sample table has exrdeepinfo's sample count", len(rows) == expected["sample_count"] == 3, rows)
    for i, (row, s) in enumerate(zip(rows, expected["samples"])):
        same = (int(row["#"]) == s["file_index"] and close(row["Z"], s["Z"]) and close(row["ZBack"], s["ZBack"])
                and all(close(row[c], v) for c, v in s["channels"].items())
                and row["flags"] == s["flag_names"] and row["mask"] == s["mask"] and close(row["coverage"], s["coverage"]))
        check(f"sample {i} in the table equals exrdeepinfo --pixel --json", same, (row, s))
    grids = driver.find_elements(By.CSS_SELECTOR, "#samples-a .mask")
    check("each sample's mask drawn as an 8x8 grid", len(grids) == 3 and all(
        len(g.find_elements(By.TAG_NAME, "span")) == 64 for g in grids))
    masks = shown("flat-a")
    check("displayed value with masks equals exrdeepinfo's flattened",
          all(close(masks[k], v) for k, v in expected["flattened"].items()), (masks, expected["flattened"]))
    before = image_pixel("image-a", 96, 34)

    by_id("legacy").click()
    wait_images()
    time.sleep(0.5)
    legacy = shown("flat-a")
    check("legacy on: displayed value equals exrdeepinfo's flattened_legacy",
          all(close(legacy[k], v) for k, v in expected["flattened_legacy"].items()), (legacy, expected["flattened_legacy"]))
    check("legacy changes the pixel's R as the flatten tools do (0.8587 -> 0.8999)",
          close(masks["R"], 0.85874939) and close(legacy["R"], 0.89990234375), (masks["R"], legacy["R"]))
    after = image_pixel("image-a", 96, 34)
    check("legacy changes the image's pixel", before != after, (before, after))
    by_id("legacy").click()

    # Depth slice [15, 30]: only the floor (Z 20) remains, and the pixel flattens to it alone.
    floor = expected["samples"][2]
    by_id("slice").click()
    for field, value in [("near", "15"), ("far", "30")]:
        el = by_id(field)
        el.clear()
        el.send_keys(value)
        driver.execute_script("arguments[0].dispatchEvent(new Event('change'))", el)
    wait.until(lambda d: len(table("samples-a")) == 1)
    wait_images()
    time.sleep(0.5)
    sliced = shown("flat-a")
    check("depth slice: one sample left, the floor", close(table("samples-a")[0]["Z"], 20.0), table("samples-a"))
    check("depth slice: re-flattened value is the floor's colour",
          all(close(sliced[c], floor["channels"][c]) for c in "RGBA"), (sliced, floor["channels"]))
    screenshot("inspector-slice")
    by_id("slice").click()
    wait.until(lambda d: len(table("samples-a")) == 3)

    # A subpixel and its alpha / transmittance curves.
    by_id("sub-3-3").click()
    wait.until(lambda d: d.find_element(By.ID, "subpixel-info").text.startswith("subpixel (3, 3)"))
    paths = driver.find_elements(By.CSS_SELECTOR, "#curve path")
    check("subpixel plot draws alpha and transmittance", len(paths) == 2 and all(
        len(p.get_attribute("d")) > 200 for p in paths))
    check("subpixel's covering samples are marked", len(driver.find_elements(By.CSS_SELECTOR, "#samples-a tr.covering")) == 3)
    by_id("show-3d").click()
    time.sleep(1.5)
    screenshot("inspector-pixel")

    # A/B: the paper's case A (both cards on the left half) against case B (opposite halves).
    Select(by_id("file-a")).select_by_value("1")
    Select(by_id("file-b")).select_by_value("2")
    by_id("compare").click()
    wait_images()
    time.sleep(0.5)
    click_pixel("image-a", 1, 2, 4, 4)
    a, b = shown("flat-a"), shown("flat-b")
    check("A/B: case A flattens to 0.5 red, alpha 0.5", close(a["R"], 0.5) and close(a["A"], 0.5) and close(a["B"], 0), a)
    check("A/B: case B flattens to 0.5 red + 0.5 blue, alpha 1", close(b["R"], 0.5) and close(b["B"], 0.5) and close(b["A"], 1), b)
    differs = [td.get_attribute("data-key") for td in driver.find_elements(By.CSS_SELECTOR, "#samples-a td.differs")]
    # The blue card lies on the left half in A, the right half in B: only its mask differs.
    check("A/B: the one difference, the second sample's mask, is marked", differs == ["mask"], differs)
    check("A/B: difference map scale is 0.5", "top of scale: 0.5" in by_id("caption-diff").text, by_id("caption-diff").text)
    check("A/B: difference map shows the pixel", image_pixel("image-diff", 1, 2)[:3] != [0, 0, 0] and
          image_pixel("image-diff", 0, 0)[:3] == [0, 0, 0])
    screenshot("inspector-ab")
finally:
    logs = []
    try:
        logs = [l for l in driver.get_log("browser") if l["level"] == "SEVERE"]
    except Exception:
        pass
    driver.quit()
check("no errors in the browser console", not logs, logs)
sys.exit(1 if failures else 0)
