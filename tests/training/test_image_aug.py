"""Wrist-camera augmentation: shapes, what a shift moves, what the colour factors keep."""

import torch

from trantac.training.image_aug import augment_images, draw_augmentation


def _img(b=3, to=2, h=20, w=24):
    g = torch.Generator().manual_seed(0)
    return torch.rand(b, to, 3, h, w, generator=g)


def test_identity_draws_leave_the_images_as_they_are():
    img = _img()
    out = augment_images(img, 4, torch.full((3, 2), 4), torch.ones(3, 3))
    assert torch.equal(out, img)


def test_a_shift_moves_every_frame_of_a_sample_alike_and_replicates_the_border():
    img = _img()
    out = augment_images(img, 4, torch.tensor([[4, 6], [4, 4], [8, 0]]), torch.ones(3, 3))
    # sample 0: crop 2 px to the right of centre -> pixel (y, x) shows (y, x + 2)
    assert torch.equal(out[0, :, :, :, :-2], img[0, :, :, :, 2:])
    assert torch.equal(out[0, :, :, :, -2:], img[0, :, :, :, -1:].expand(-1, -1, -1, 2))
    assert torch.equal(out[1], img[1])
    assert torch.equal(out[2, :, :, :-4, 4:], img[2, :, :, 4:, :-4])


def test_colour_factors_stay_in_range_and_keep_a_grey_image_grey():
    img = _img()
    grey = img.mean(dim=2, keepdim=True).expand(-1, -1, 3, -1, -1).contiguous()
    g = torch.Generator().manual_seed(1)
    offsets, factors = draw_augmentation(3, 4, 0.2, g)
    assert offsets.min() >= 0 and offsets.max() <= 8 and factors.min() >= 0.8 and factors.max() <= 1.2
    out = augment_images(grey, 0, torch.zeros(3, 2, dtype=torch.long), factors)
    assert out.min() >= 0 and out.max() <= 1
    torch.testing.assert_close(out[:, :, 0], out[:, :, 1])  # saturation does nothing to grey
    assert not torch.allclose(out, grey)


def test_a_colour_cast_scales_each_channel_of_every_frame_alike():
    from trantac.training.image_aug import cast_color, color_gains

    img = _img() * 0.5
    gains = color_gains(3, 0.3, torch.Generator().manual_seed(1))
    assert gains.shape == (3, 3) and bool(((gains >= 0.7) & (gains <= 1.3)).all())
    out = cast_color(img, gains)
    torch.testing.assert_close(out, img * gains[:, None, :, None, None])
    assert torch.equal(cast_color(img, torch.ones(3, 3)), img)
    assert float(cast_color(torch.ones(1, 1, 3, 2, 2), torch.full((1, 3), 1.3)).max()) == 1.0  # clipped
