"""The perception layer: what is in a view and where.

Top views of a camera frame, change detection (image subtraction and thresholding),
footprints, features and matching (SIFT + RANSAC, window search), the homography's
decomposition into a turn (eqs. 4.1-4.5), and heights without depth. Imports the camera layer
and the root records, never learning or execution.
"""
