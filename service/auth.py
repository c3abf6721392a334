"""The bearer-token check. With ``WCSPH_API_TOKEN`` unset the service is open (it listens on
127.0.0.1 by default); with it set, every router but /health requires ``Authorization: Bearer TOKEN``."""
from __future__ import annotations

import hmac

from fastapi import Depends, HTTPException
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from service.deps import get_settings
from service.settings import Settings

bearer = HTTPBearer(auto_error=False, description="the service's WCSPH_API_TOKEN")


def require_token(credentials: HTTPAuthorizationCredentials | None = Depends(bearer),
                  settings: Settings = Depends(get_settings)) -> None:
    expected = settings.token()
    if expected is None:
        return
    given = credentials.credentials if credentials is not None else ""
    # Constant-time comparison, so response timing does not leak how much of a guess was right.
    if not hmac.compare_digest(given.encode(), expected.encode()):
        raise HTTPException(401, "missing or wrong bearer token",
                            headers={"WWW-Authenticate": "Bearer"})
