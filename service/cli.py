"""`wcsph serve`: registered with the `wcsph` entry (``wcsph/__init__.py``). The parser only: the
command is named 'service.main:cmd_serve', which the dispatcher imports (FastAPI, uvicorn) only when
`wcsph serve` runs."""


def register_serve(sub):
    serve = sub.add_parser("serve", help="run the job service (HTTP)")
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=int, default=8000)
    serve.set_defaults(func="service.main:cmd_serve")
