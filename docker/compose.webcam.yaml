# Overlay of compose.yaml: the hand tracker reads the host's webcam /dev/video0 instead of a video.
#   docker compose -f docker/compose.yaml -f docker/compose.webcam.yaml up
services:
  hand_tracker:
    devices:
      - /dev/video0:/dev/video0
    environment:
      HAND_SOURCE: "0"
