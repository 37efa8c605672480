"""The HTTP service (`tessera serve`): FastAPI app, chat, missions, persistence.

- `app`: `create_app(settings)`: the lifespan (store, bus, mission manager, workers) and the routers.
- `routes/`: one router per resource (health, chat, missions, agents); `openai_api`: the OpenAI
  chat-completions protocol, a router whose route class gives OpenAI-shaped errors.
- `http_errors`: ApiError and the two JSON error shapes; `limits`: the body-size limit; `deps`: the
  token check and the lifespan's parts as dependencies.
- `chat`: a conversation turn: plan, follow-up edit, or command (go, status, cancel).
- `missions`: missions as resources, planned against the live team, executed one at a time;
  `event_stream`: a mission's SSE stream, driven by the manager's notifications.
- `store/`: one store interface, SQLite (WAL; the default) or PostgreSQL: conversations, missions,
  the append-only event log, block poses, people's durations; migrations; `tessera db copy`.
"""
