"""Young's modulus of the seed paper's cell, and Mietke scaling

Wittwer et al. 2022: a cell of radius 7.82 um with E = 1 kPa in a 20 um
square channel at 0.04 uL/s (0.6 % MC-PBS, power law m = 0.4057 Pa s^n,
n = 0.6039) deforms to D = 0.086 at a projected area of about 192 um^2.
Looking that event up in HE-3D-FEM-22 at the table's own conditions gives
back about 1 kPa. The same cell measured in a 30 um channel at the same
stress scale eta Q / W^3 (flow rate x (30/20)^3) has (30/20)^2 times the
area, the same deformation and the same modulus.
"""
import dclab_hyperlut

AREA = 192.0  # um^2
DEFORM = 0.0836

reference = dict(medium=6.0, temperature=None, visc_model=None,
                 channel_width=20.0, flow_rate=0.04, px_um=0,
                 lut_data="HE-3D-FEM-22")
E_20 = float(dclab_hyperlut.get_emodulus(DEFORM, AREA, **reference))

scaled = {**reference, "channel_width": 30.0,
          "flow_rate": 0.04 * (30 / 20)**3}
E_30 = float(dclab_hyperlut.get_emodulus(DEFORM, AREA * (30 / 20)**2,
                                         **scaled))

# a shear-thinning buffer given by its power law instead of a viscosity
fluid = dclab_hyperlut.PowerLaw(m=0.4057, n=0.6039)
E_pl = float(dclab_hyperlut.get_emodulus(
    DEFORM, AREA, **{**reference, "medium": fluid}))

if __name__ == "__main__":
    print(f"E at 20 um: {E_20:.4f} kPa")
    print(f"E at 30 um, scaled flow rate: {E_30:.4f} kPa")
    print(f"E with the power law m=0.4057, n=0.6039 "
          f"({fluid.apparent_viscosity(20, 0.04):.3f} mPa s): {E_pl:.4f} kPa")
