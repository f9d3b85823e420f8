"""The FastAPI server the browser editor talks to (see :func:`snapwright.server.app.create_app`)."""
