"""Training of the project's own SuperPoint and LightGlue weights (issue 6).

Stages (each a script in training/, each resumable, each CPU by default and `--device cuda`
when a GPU is available):

1. train_magicpoint.py        detector pre-training on synthetic shapes (synthetic_shapes.py)
2. homographic_adaptation.py  pseudo ground-truth keypoints on Debian photographs (photos.py)
3. train_superpoint.py        joint detector + descriptor training on homography pairs with the
                              project's degradations (photometric.py, homographies.py)
4. train_lightglue.py         LightGlue-architecture matcher on pairs of our descriptors
5. export_models.py / eval_features.py  shipped weights and the model card's metrics

Round 5 adds distill.py (train_superpoint.py --teacher: XFeat from ../shared/weights as a
training-time teacher) and the hard augmentations of photometric.py (--hard-augment).

The models themselves are the reference definitions in training/supervins_models (shared with
the C++ parity tests); this package only trains them.
"""
