# The camera above the board: Intel RealSense D435, colour stream with depth aligned to it.
# Intrinsics are the D435's factory colour intrinsics (facts/armlab.md). Pixel (u, v) has its
# centre at image coordinates (u, v) (OpenCV's convention).
model: RealSense D435
width: 640
height: 480
intrinsics: {fx: 608.0704, fy: 608.2894, cx: 317.8551, cy: 239.5375}
# Brown-Conrady lens distortion, OpenCV's coefficients (missing terms are 0; all 0 is a pinhole).
# The D435's factory calibration reports all five as 0 for the colour stream; Intel says that
# leaves about 1 px uncorrected at the image's extremes (librealsense issue #1430). These are the
# size an OpenCV checkerboard calibration of a small wide lens gives (k1 ~ 0.1, k2 ~ -0.2, a few
# 1e-4 of decentring): up to 4 px of displacement at mid radius, so vision has to undo it. Replace
# them with your own camera's calibration (`armlabd calibrate intrinsics`).
distortion: {k1: 0.10, k2: -0.20, p1: 0.0008, p2: -0.0005, k3: 0}
frame_rate: 30 Hz

# What the simulated camera reproduces of the real one.
depth:
  min_range: 0.2 m
  max_range: 3 m
  noise_rms_at_1m: 1.5 mm   # grows with the square of the distance
  edge_step: 12 mm          # a depth step this large between neighbours is an edge
  edge_hole_fraction: 0.6   # share of edge pixels that read 0 (no data)
colour:
  noise_rms: 1.5            # 8-bit counts per channel
  exposure: 1.0
  white_balance: 5500       # K: light of this colour temperature renders neutral
  black_level: 0.03         # linear signal that reads black (crushes dim channels: orange turns red)
