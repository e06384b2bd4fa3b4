"""The grid-sample RoI align against torchvision's roi_align (sampling_ratio=1): values and gradients."""

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from torchvision.ops import MultiScaleRoIAlign, roi_align

from thesislib.binpicking.detection.roi_align import SingleScaleRoIAlign, roi_align_single


def _rois(generator, images, count, size, spread=0.0):
    low = torch.rand(count, 2, generator=generator) * size * (1 + 2 * spread) - spread * size
    high = low + torch.rand(count, 2, generator=generator) * size * 0.7
    index = torch.randint(images, (count, 1), generator=generator).float()
    return torch.cat([index, low, high], 1)


@pytest.mark.parametrize("aligned", [False, True])
@pytest.mark.parametrize("spread", [0.0, 0.3])  # 0.3: boxes across and beyond the map's edges
def test_values_and_gradients_match_torchvision(aligned, spread):
    g = torch.Generator().manual_seed(0)
    features = torch.randn(3, 5, 12, 10, generator=g, dtype=torch.float64, requires_grad=True)
    rois = _rois(g, 3, 40, 80, spread).double()
    ours = roi_align_single(features, rois, 7, 1 / 8, aligned)
    theirs = roi_align(features, rois, 7, 1 / 8, 1, aligned=aligned)
    torch.testing.assert_close(ours, theirs, rtol=1e-9, atol=1e-9)
    weights = torch.randn(ours.shape, generator=g, dtype=torch.float64)
    ours_grad, = torch.autograd.grad((ours * weights).sum(), features)
    theirs_grad, = torch.autograd.grad((theirs * weights).sum(), features)
    torch.testing.assert_close(ours_grad, theirs_grad, rtol=1e-9, atol=1e-9)


def test_tiny_boxes_are_widened_to_one_cell_unless_aligned():
    features = torch.arange(64.0).reshape(1, 1, 8, 8)
    rois = torch.tensor([[0, 16.0, 16.0, 16.5, 16.2]])  # narrower than one cell at scale 1/8
    for aligned in (False, True):
        torch.testing.assert_close(roi_align_single(features, rois, 2, 1 / 8, aligned),
                                   roi_align(features, rois, 2, 1 / 8, 1, aligned=aligned))


@settings(max_examples=25, deadline=None)
@given(st.integers(1, 4), st.integers(0, 12), st.integers(1, 9), st.booleans(), st.integers(0, 10_000))
def test_any_batch_matches_torchvision(images, count, size, aligned, seed):
    g = torch.Generator().manual_seed(seed)
    features = torch.randn(images, 3, 9, 9, generator=g, dtype=torch.float64)
    rois = _rois(g, images, count, 36, 0.2).double()
    torch.testing.assert_close(roi_align_single(features, rois, size, 0.25, aligned),
                               roi_align(features, rois, size, 0.25, 1, aligned=aligned), rtol=1e-9, atol=1e-9)


def test_the_box_pool_matches_torchvision_multiscale():
    g = torch.Generator().manual_seed(1)
    features = {"0": torch.randn(2, 4, 32, 32, generator=g, dtype=torch.float64)}
    boxes = [_rois(g, 1, n, 256)[:, 1:].double() for n in (5, 9)]
    shapes = [(256, 256), (256, 256)]
    ours = SingleScaleRoIAlign("0", 7)(features, boxes, shapes)
    theirs = MultiScaleRoIAlign(["0"], 7, sampling_ratio=1)(features, boxes, shapes)
    torch.testing.assert_close(ours, theirs, rtol=1e-9, atol=1e-9)


def test_bad_shapes_name_the_argument():
    with pytest.raises(ValueError, match="rois must be"):
        roi_align_single(torch.zeros(1, 1, 4, 4), torch.zeros(3, 4), 2, 1.0)
    with pytest.raises(ValueError, match="features must be"):
        roi_align_single(torch.zeros(1, 4, 4), torch.zeros(3, 5), 2, 1.0)


def test_half_precision_maps_are_cropped_in_float32_like_torchvision_under_autocast():
    g = torch.Generator().manual_seed(2)
    features = torch.randn(2, 4, 32, 32, generator=g).to(torch.bfloat16)
    rois = _rois(g, 2, 30, 256)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        ours = roi_align_single(features, rois, 7, 1 / 8, False)
        theirs = roi_align(features, rois, 7, 1 / 8, 1, aligned=False)
    assert ours.dtype == features.dtype
    # the same float32 crops up to rounding, then rounded to bfloat16: at most one bfloat16 step apart
    # (box coordinates in bfloat16 would move the samples by up to a pixel, 1/8 of a cell)
    torch.testing.assert_close(ours.float(), theirs.float(), rtol=2 ** -7, atol=2 ** -7)


def test_the_box_pool_infers_the_scale_as_torchvision_for_non_square_images():
    g = torch.Generator().manual_seed(3)
    features = {"0": torch.randn(1, 2, 64, 32, generator=g, dtype=torch.float64)}  # a 512 x 256 portrait image
    boxes = [_rois(g, 1, 6, 250)[:, 1:].double()]
    shapes = [(512, 256)]
    torch.testing.assert_close(SingleScaleRoIAlign("0", 5)(features, boxes, shapes),
                               MultiScaleRoIAlign(["0"], 5, sampling_ratio=1)(features, boxes, shapes), rtol=1e-9, atol=1e-9)
