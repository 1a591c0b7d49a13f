//! Helpers shared by the integration tests: locate and load a packaged FMU.
