"""The camera layer: from image pixels to the table frame.

Calibration (a homography by SVD/DLT from point pairs, or from fiducials found in each image),
the camera's pose, lens intrinsics and distortion, and the rectified top-view canvas. Imports
only the root records (:mod:`vsl.records`, :mod:`vsl.geometry`, :mod:`vsl.errors`).
"""
