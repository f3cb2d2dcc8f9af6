"""The camera layer: from image pixels to the table frame, and recordings as streams of frames.

Calibration (a homography by SVD/DLT from point pairs, or from fiducials found in each image),
the camera's pose, lens intrinsics and distortion, the rectified top-view canvas, exposure
(:mod:`vsl.camera.exposure`), and recordings read frame by frame (:mod:`vsl.camera.recording`)
and cut into operations by stillness (:mod:`vsl.camera.cutting`). Imports only the root records
(:mod:`vsl.records`, :mod:`vsl.geometry`, :mod:`vsl.errors`, :mod:`vsl.io`).
"""
