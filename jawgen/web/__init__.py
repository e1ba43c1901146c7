"""`jawgen serve`: the design tool in a browser (issue 20; docs/serve.md).

jobs.py holds the job model and the work a worker process does (no web framework: it calls the library API);
app.py is the Starlette application (the optional extra `[web]`); static/ is the page (HTML, JS, CSS, no
CDN)."""
