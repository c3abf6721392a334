# docker compose -f docker/compose.yaml up --build
# Set WCSPH_API_TOKEN (e.g. in a .env file next to this one) before exposing the port beyond localhost.
services:
  wcsph:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: wcsph:latest
    ports:
      - "127.0.0.1:8000:8000"
    environment:
      WCSPH_DATA: /data
      WCSPH_API_TOKEN: ${WCSPH_API_TOKEN:-}
      WCSPH_MAX_RANKS: ${WCSPH_MAX_RANKS:-4}
      WCSPH_MAX_CONCURRENT: ${WCSPH_MAX_CONCURRENT:-}
    volumes:
      - wcsph-data:/data
    # A real init as PID 1 reaps orphaned MPI processes (python as PID 1 would not).
    init: true
    # MPI ranks talk through shared memory; Docker's default 64 MB /dev/shm is small for them.
    shm_size: "1gb"
    restart: unless-stopped

volumes:
  wcsph-data:
