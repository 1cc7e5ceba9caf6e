"""A headless Chromium for the browser tests and the interactive benchmark (Debian's, through Selenium).

Needs the ``test`` extra (selenium) and Debian's ``chromium`` and
``chromium-driver`` (``make browser``, which ``make test`` runs, installs them).
"""

from pathlib import Path

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")

#: Chromium's flags: headless as root in a sandbox without a network; WebGL in software (Meshcat draws with three.js).
CHROMIUM_FLAGS = (
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-dev-shm-usage",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
)


def missing_browser() -> list[str]:
    """The browser's files that are not installed (empty when it can run)."""
    return [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not p.exists()]


def headless_chromium(window: tuple[int, int] = (960, 640)):
    """A Selenium WebDriver on a new headless Chromium of ``window`` pixels (call ``quit()`` when done).

    Chromium draws Meshcat's WebGL in software, every frame: its CPU time grows with the pixels.
    """
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--window-size={int(window[0])},{int(window[1])}")
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    driver.set_page_load_timeout(60)
    return driver
