"""Driving the demo page in headless Chromium with Selenium (the system's browser and driver, no
download): used by the browser test, and to make the README's screenshot of a running ``m2l demo``:

    .venv/bin/python tests/demo_browser.py http://127.0.0.1:7860/ "a person walks forward slowly" shot.png
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path


@dataclass
class Screenshot:
    path: Path
    images: int  # animations shown in the gallery
    captions: list[str]
    texts: dict[str, str]
    seconds: float  # from pressing Generate to every animation shown


def _driver(browser: str, driver: str, width: int, height: int):  # noqa: ANN202
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = browser
    for flag in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu",
                 f"--window-size={width},{height}"):  # fmt: skip
        options.add_argument(flag)
    return webdriver.Chrome(service=Service(executable_path=driver), options=options)


def screenshot_generate(url: str, sentence: str, out: Path, browser: str, driver: str, width: int = 1400,
                        height: int = 1100, timeout: float = 180.0) -> Screenshot:  # fmt: skip
    """Load the page, type ``sentence``, press Generate, wait for the gallery's animations, save a PNG."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support import expected_conditions as ec
    from selenium.webdriver.support.ui import WebDriverWait

    chrome = _driver(browser, driver, width, height)
    try:
        chrome.get(url)
        wait = WebDriverWait(chrome, timeout)
        box = wait.until(ec.element_to_be_clickable((By.CSS_SELECTOR, "textarea, input[type=text]")))
        box.clear()
        box.send_keys(sentence)
        button = next(b for b in chrome.find_elements(By.TAG_NAME, "button") if b.text.strip() == "Generate")
        started = time.perf_counter()
        button.click()

        def shown(d):  # noqa: ANN001, ANN202
            images = d.find_elements(By.CSS_SELECTOR, "#generate-gallery img")
            loaded = [i for i in images if d.execute_script("return arguments[0].complete && "
                                                            "arguments[0].naturalWidth > 0", i)]  # fmt: skip
            return loaded if loaded and len(loaded) == len(images) else False

        images = wait.until(shown)
        seconds = time.perf_counter() - started
        time.sleep(1.0)  # let the animations draw a few frames
        message = chrome.find_element(By.ID, "generate-message").text.strip()
        captions = [c.text.strip() for c in chrome.find_elements(By.CSS_SELECTOR, "#generate-gallery .caption-label")]
        if not captions:
            captions = [i.get_attribute("alt") or "" for i in images]
        out.parent.mkdir(parents=True, exist_ok=True)
        chrome.save_screenshot(str(out))
        return Screenshot(out, len(images), captions, {"message": message}, seconds)
    finally:
        chrome.quit()


if __name__ == "__main__":
    import shutil
    import sys

    if len(sys.argv) != 4:
        sys.exit("usage: demo_browser.py URL SENTENCE OUT.png")
    shot = screenshot_generate(sys.argv[1], sys.argv[2], Path(sys.argv[3]), shutil.which("chromium") or "chromium",
                               shutil.which("chromedriver") or "chromedriver")  # fmt: skip
    print(
        f"{shot.path}: {shot.images} animations, {shot.seconds:.1f} s from Generate to the animations; "
        f"{shot.texts['message'].splitlines()[0]}"
    )
