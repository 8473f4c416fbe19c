/*---------------------------------------------------------------------------*\
  grit OpenFOAM plugin: model-A CFD-DEM fluid step with optional two-phase VOF
  (thesis Eqs. 3.14, 3.40-3.45) on Debian's OpenFOAM v1912 libraries, behind the C ABI
  of grit_openfoam.h. One translation unit, built by grit's build.rs (feature `openfoam`).

  One-phase step (mirrors grit's native PISO, src/fluid/piso.rs, term by term):

    UEqn:  ddt(eps rho, U) + div(rho phi, U) - laplacian(eps mu, U)
             - div(eps mu dev2(T(grad U))) + Sp(Ksl, U)
               == Ksl Us + fExpl                      [solve with -eps grad(p_rgh)]
    rAU = 1/A,  HbyA = rAU H,  Dp = eps^2 rAU on faces across void-fraction steps
    phiHbyA = flux(eps HbyA) across steps + interpolate(eps) interpolate(rho rAU) ddtCorr
    pEqn:  laplacian(Dp, p_rgh) == div(phiHbyA) + ddt(eps)
    phi = phiHbyA - pEqn.flux(),  U = reconstruct(phi)/eps
    "across steps" (grit's src/fluid/eps_step.rs, term by term): with the porous factor
    pi = eps A0/A and rAU0 = eps/A0 (A0 = A - Ksl), a face's two sides have D = pi rAU0f
    (rAU0f linear): Dp is their weighted harmonic mean, eps HbyA is weighted by each side's
    share of the face's resistance, and grad(p_rgh) (the predictor's and the one handed to
    the grains) takes face values weighted by conductance plus the step the two half-cells'
    pressure fluxes need to agree. All are linear interpolation where pi is even.

  Two-phase step (interFoam's algorithm, MPPICInterFoam's eps-weighted MULES, model A):

    alpha: ddt(eps, alpha1) + div(alphaPhi) = Sp alpha1, alphaPhi = flux(phi, alpha1, vanLeer)
           + phir alpha1 alpha2 (phir = cAlpha |phi|/|Sf| nHatf), MULES-limited to [0, 1];
           Sp = ddt(eps) + div(phi) is the flux's continuity defect against this step's eps
           (zero for a static bed, so each phase's volume is conserved exactly).
    rho = alpha1 rho1 + alpha2 rho2, mu = alpha1 mu1 + alpha2 mu2 (Eqs. 3.41-3.42)
    UEqn:  ddt(eps rho, U) + div(rhoPhi, U) - laplacian(eps mu, U)
             - div(eps mu dev2(T(grad U))) + Sp(Ksl, U) == Ksl Us + fExpl
           [solve with eps reconstruct((fSigma - ghf snGrad(rho) - snGrad(p_rgh)) |Sf|)]
           fSigma = interpolate(sigma K) snGrad(alpha1): the mixture's
           surfaceTensionForce() (CSF, Eq. 3.36's F^sigma; sigma from transportProperties)
    phiHbyA = interpolate(eps) flux(HbyA) + interpolate(eps) interpolate(rho rAU) ddtCorr
              + phig,  phig = Dp (fSigma - ghf snGrad(rho)) |Sf|
    pEqn as above; U = HbyA + rAU eps reconstruct((phig - pEqn.flux())/Dp), and
    reconstruct(phi)/eps next to void-fraction steps (two rings around them); Dp and
    phiHbyA across steps as one phase

  phi is the superficial (eps-weighted) volumetric flux, U the interstitial velocity,
  p = p_rgh + rho g.x + pRef.

  ddt(eps) (continuity, ddt(eps rho, U), ddtCorr) is (eps - eps.oldTime())/dt, with
  eps.oldTime() (gritProperties ddtVoidFraction, voidFractionRate):
    ddtVoidFraction no:           eps (frozen over the step);
    positions:                    the previous exchange's eps (the first step: eps);
    solidFlux:                    eps - dt div(phiS), phiS = flux((1 - eps) Us), from the
                                  solid continuity ddt(1 - eps) + div((1 - eps) Us) = 0
                                  (Eq. 3.13's partner), as grit's native
                                  VoidFractionRate::SolidFlux.

  Errors are thrown as Foam::error (throwExceptions) and handed
  back as strings; nothing here calls exit(). No argList is built (its destructor ends the
  process and it installs signal handlers).
\*---------------------------------------------------------------------------*/

#include "fvCFD.H"
#include "immiscibleIncompressibleTwoPhaseMixture.H"
#include "MULES.H"
#include "CMULES.H"
#include "EulerDdtScheme.H"
#include "gaussConvectionScheme.H"
#include "upwind.H"
#include "subCycle.H"
#include "fixedGradientFvPatchFields.H"
#include "emptyFvPatch.H"
#include "emptyFvPatchFields.H"
#include "extrapolatedCalculatedFvPatchFields.H"
#include "constrainHbyA.H"
#include "uniformDimensionedFields.H"

#include "grit_openfoam.h"

#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <string>

using namespace Foam;

struct GritOf
{
    std::string error;

    // Declaration order is destruction order reversed: fields die before mesh and Time.
    std::unique_ptr<Time> runTime;
    std::unique_ptr<fvMesh> mesh;

    bool twoPhase = false;
    bool correctPhi = true;
    bool momentumPredictor = true;
    bool ddtCorr = true;
    // Keep ddt(eps) (continuity, ddt(eps rho, U), the alpha equation); false: eps frozen.
    bool ddtVoidFraction = true;
    // With ddtVoidFraction: eps.oldTime() from the solid flux, not the previous exchange.
    bool solidFluxRate = false;
    label nCorr = 2;
    label nNonOrth = 1;
    scalar pRef = 0;
    vector g = Zero;
    // Reference point of the hydrostatic split: gh = g.(x - hRefPoint).
    vector hRefPoint = Zero;
    // One-phase properties.
    scalar rho0 = 1000;
    scalar nu0 = 1e-6;

    std::unique_ptr<volVectorField> U;
    std::unique_ptr<volScalarField> p_rgh;
    std::unique_ptr<surfaceScalarField> phi;
    std::unique_ptr<volScalarField> eps;
    std::unique_ptr<volScalarField> ksl;
    std::unique_ptr<volVectorField> us;
    std::unique_ptr<volVectorField> fExpl;
    std::unique_ptr<immiscibleIncompressibleTwoPhaseMixture> mixture;
    std::unique_ptr<surfaceScalarField> alphaPhi;
    // The volumetric flux the alpha equation used this step (phase 2: phiAlpha - alphaPhi).
    std::unique_ptr<surfaceScalarField> phiAlpha;
    std::unique_ptr<surfaceScalarField> rhoPhi;
    std::unique_ptr<volScalarField> rho;
    std::unique_ptr<volScalarField> mu;
    std::unique_ptr<volScalarField> epsRho;
    std::unique_ptr<volScalarField> gh;
    std::unique_ptr<surfaceScalarField> ghf;
    std::unique_ptr<volScalarField> p;
    std::unique_ptr<volVectorField> gradP;
    std::unique_ptr<volVectorField> divTau;
    std::unique_ptr<fvVectorMatrix> UEqn;
    // One phase, the last pressure corrector's face interpolation across void-fraction
    // steps: pi and rAU0 per cell, and each cell's grad(p_rgh) of its momentum equation,
    // (HbyA - U)/(rAU eps).
    scalarField stepPi;
    scalarField stepRau0;
    vectorField stepGradEqn;

    bool first = true;
    // Whether the void fraction changed in the previous step (its flux then satisfied that
    // step's ddt(eps), not a zero one).
    bool epsChangedLast = false;
    double report[GRIT_OF_REPORT_LEN];

    GritOf()
    {
        for (double& r : report) r = 0;
    }
};


namespace
{

void setError(GritOf* h, const std::string& where, const std::string& what)
{
    std::string m = where + ": " + what;
    // OpenFOAM messages carry trailing newlines and banners; keep them readable.
    while (!m.empty() && (m.back() == '\n' || m.back() == ' ')) m.pop_back();
    if (h) h->error = m;
}

std::string foamMessage(const Foam::error& e)
{
    std::string m = e.message();
    return m.empty() ? std::string(e.what()) : m;
}

// Run body, turning every exception into an error string. Returns 0 on success.
template<class F>
int guarded(GritOf* h, const char* where, F body)
{
    if (!h) return 1;
    try
    {
        body();
        return 0;
    }
    catch (const Foam::error& e)
    {
        setError(h, where, foamMessage(e));
    }
    catch (const std::exception& e)
    {
        setError(h, where, e.what());
    }
    catch (...)
    {
        setError(h, where, "unknown C++ exception");
    }
    return 1;
}

void quietFoam()
{
    const char* v = std::getenv("GRIT_OPENFOAM_VERBOSE");
    if (!(v && *v && std::strcmp(v, "0") != 0))
    {
        Foam::messageStream::level = 0;
    }
    FatalError.throwExceptions();
    FatalIOError.throwExceptions();
}

// Superficial flux on the fixed-velocity patches: eps_b U_b . Sf (walls give 0); not on
// inflow-outflow velocity patches (pressureInletOutletVelocity: fixesValue, assignable),
// whose flux the pressure sets.
void setBoundaryFlux(GritOf& s)
{
    surfaceScalarField::Boundary& phib = s.phi->boundaryFieldRef();
    forAll(phib, patchi)
    {
        const fvPatchVectorField& Up = s.U->boundaryField()[patchi];
        if (Up.fixesValue() && !Up.assignable())
        {
            phib[patchi] =
                s.eps->boundaryField()[patchi]
               *(Up & s.mesh->Sf().boundaryField()[patchi]);
        }
    }
}

// Rhie-Chow time-derivative consistency flux per unit time (Euler), OpenFOAM's
// fvcDdtPhiCorr with the eps-weighted old velocity:
//   dphi = phi0 - interpolate(eps0 U0) . Sf,  coeff = 1 - min(|dphi|/(|phi0| + small), 1).
// small = SMALL (as interFoam). One phase: internal faces only (grit's Coupling::MODEL_A,
// src/fluid/p_eqn.rs); two-phase: boundary faces too except fixed-value velocity patches.
tmp<surfaceScalarField> ddtCorrFlux(const GritOf& s, bool internalOnly)
{
    const fvMesh& mesh = *s.mesh;
    const surfaceScalarField& phi0 = s.phi->oldTime();
    surfaceScalarField dphi
    (
        "dphi",
        phi0 - fvc::dotInterpolate(mesh.Sf(), s.eps->oldTime()*s.U->oldTime())
    );
    surfaceScalarField coeff
    (
        "ddtCouplingCoeff",
        scalar(1)
      - min(mag(dphi)/(mag(phi0) + dimensionedScalar("small", phi0.dimensions(), SMALL)), scalar(1))
    );
    surfaceScalarField::Boundary& cb = coeff.boundaryFieldRef();
    forAll(cb, patchi)
    {
        if (internalOnly || s.U->boundaryField()[patchi].fixesValue())
        {
            cb[patchi] = 0;
        }
    }
    return tmp<surfaceScalarField>::New
    (
        "ddtCorr",
        coeff*dphi/mesh.time().deltaT()
    );
}

// Normal gradient of p_rgh on the flux-specified (fixedGradient) patches such that the
// pressure-equation flux closes the prescribed boundary flux:
//   phiHbyA_b - Dp_b |Sf| snGrad = eps_b U_b . Sf.
void setFluxPressureGradient
(
    GritOf& s,
    const surfaceScalarField& phiHbyA,
    const surfaceScalarField& Dp
)
{
    const fvMesh& mesh = *s.mesh;
    volScalarField::Boundary& pb = s.p_rgh->boundaryFieldRef();
    forAll(pb, patchi)
    {
        if (isA<fixedGradientFvPatchScalarField>(pb[patchi]))
        {
            fixedGradientFvPatchScalarField& pp =
                refCast<fixedGradientFvPatchScalarField>(pb[patchi]);
            const scalarField& magSf = mesh.magSf().boundaryField()[patchi];
            const vectorField& Sf = mesh.Sf().boundaryField()[patchi];
            const scalarField phiB
            (
                s.eps->boundaryField()[patchi]*(s.U->boundaryField()[patchi] & Sf)
            );
            const scalarField& ph = phiHbyA.boundaryField()[patchi];
            const scalarField& dp = Dp.boundaryField()[patchi];
            scalarField& gr = pp.gradient();
            forAll(gr, i)
            {
                const scalar c = dp[i]*magSf[i];
                gr[i] = c > 0 ? (ph[i] - phiB[i])/c : 0;
            }
        }
    }
}


// The face interpolation across void-fraction steps (grit's eps_step::Faces).
struct EpsStepFaces
{
    const fvMesh& mesh;
    const scalarField& pi;
    const scalarField& rau0;

    void sides(label f, scalar& dO, scalar& dN) const
    {
        const label o = mesh.owner()[f];
        const label n = mesh.neighbour()[f];
        const scalar w = mesh.weights()[f];
        const scalar r = w*rau0[o] + (1 - w)*rau0[n];
        dO = pi[o]*r;
        dN = pi[n]*r;
    }
    scalar diffusivity(label f) const
    {
        scalar dO, dN;
        sides(f, dO, dN);
        const scalar w = mesh.weights()[f];
        const scalar den = w*dN + (1 - w)*dO;
        return den > 0 ? dO*dN/den : 0;
    }
    scalar fluxWeight(label f) const
    {
        scalar dO, dN;
        sides(f, dO, dN);
        const scalar w = mesh.weights()[f];
        const scalar den = w*dN + (1 - w)*dO;
        return den > 0 ? w*dN/den : w;
    }
    scalar pressure(label f, scalar pO, scalar pN, scalar gO, scalar gN) const
    {
        scalar dO, dN;
        sides(f, dO, dN);
        const scalar w = mesh.weights()[f];
        const scalar den = w*dO + (1 - w)*dN;
        if (!(den > 0)) return w*pO + (1 - w)*pN;
        const scalar wp = w*dO/den;
        return wp*pO + (1 - wp)*pN
            + w*(1 - w)*(dO*gO - dN*gN)/(mesh.nonOrthDeltaCoeffs()[f]*den);
    }
};

// Gauss gradient of p_rgh with the step-aware face values (one phase); the boundary
// values are p_rgh's patch values, as fvc::grad's.
tmp<volVectorField> stepGrad(const GritOf& s, const volScalarField& p)
{
    const fvMesh& mesh = *s.mesh;
    tmp<volVectorField> tg
    (
        new volVectorField
        (
            IOobject("stepGrad(" + p.name() + ")", mesh.time().timeName(), mesh),
            mesh,
            dimensionedVector(p.dimensions()/dimLength, Zero),
            extrapolatedCalculatedFvPatchVectorField::typeName
        )
    );
    vectorField& g = tg.ref().primitiveFieldRef();
    const EpsStepFaces faces{mesh, s.stepPi, s.stepRau0};
    const labelUList& own = mesh.owner();
    const labelUList& nei = mesh.neighbour();
    const vectorField& Sf = mesh.Sf().primitiveField();
    const scalarField& magSf = mesh.magSf().primitiveField();
    forAll(own, f)
    {
        const label o = own[f];
        const label n = nei[f];
        const vector nf = Sf[f]/magSf[f];
        const scalar pf = faces.pressure
        (
            f, p[o], p[n], s.stepGradEqn[o] & nf, s.stepGradEqn[n] & nf
        );
        g[o] += pf*Sf[f];
        g[n] -= pf*Sf[f];
    }
    forAll(mesh.boundary(), patchi)
    {
        if (isA<emptyFvPatch>(mesh.boundary()[patchi])) continue;
        const labelUList& fc = mesh.boundary()[patchi].faceCells();
        const vectorField& Sb = mesh.Sf().boundaryField()[patchi];
        const scalarField& pb = p.boundaryField()[patchi];
        forAll(fc, i)
        {
            g[fc[i]] += pb[i]*Sb[i];
        }
    }
    g /= mesh.V().field();
    tg.ref().correctBoundaryConditions();
    return tg;
}

// The share of each cell's velocity taken from its fluxes (grit's eps_step::flux_velocity_share):
// one phase all of it; two phases 1 in cells with a face across a step of pi and two rings
// around them, 0 where pi is even, linear over the first 1e-3 of contrast.
scalarField fluxVelocityShare(const GritOf& s)
{
    const fvMesh& mesh = *s.mesh;
    if (!s.twoPhase) return scalarField(mesh.nCells(), 1.0);
    const labelUList& own = mesh.owner();
    const labelUList& nei = mesh.neighbour();
    scalarField lambda(mesh.nCells(), 0.0);
    forAll(own, f)
    {
        const scalar a = s.stepPi[own[f]];
        const scalar b = s.stepPi[nei[f]];
        const scalar l = min((1 - min(a, b)/max(a, b))/1e-3, scalar(1));
        lambda[own[f]] = max(lambda[own[f]], l);
        lambda[nei[f]] = max(lambda[nei[f]], l);
    }
    if (max(lambda) == 0) return lambda;
    for (label ring = 0; ring < 2; ring++)
    {
        const scalarField prev(lambda);
        forAll(own, f)
        {
            lambda[own[f]] = max(lambda[own[f]], prev[nei[f]]);
            lambda[nei[f]] = max(lambda[nei[f]], prev[own[f]]);
        }
    }
    return lambda;
}

// ddtCorr on interFoam's share of the cell velocity only: where the velocity is the fluxes'
// own, phi0 - flux(eps0 U0) is the part of the old flux the cells cannot carry, and fed back
// step after step it grows (grit's p_eqn.rs). A face takes the larger share of its cells.
void keepDdtCorrOffFluxVelocity(const fvMesh& mesh, const scalarField& lambda, surfaceScalarField& corr)
{
    const labelUList& own = mesh.owner();
    const labelUList& nei = mesh.neighbour();
    scalarField& ci = corr.primitiveFieldRef();
    forAll(ci, f)
    {
        ci[f] *= 1 - max(lambda[own[f]], lambda[nei[f]]);
    }
    surfaceScalarField::Boundary& cb = corr.boundaryFieldRef();
    forAll(cb, patchi)
    {
        const labelUList& fc = mesh.boundary()[patchi].faceCells();
        forAll(cb[patchi], i)
        {
            cb[patchi][i] *= 1 - lambda[fc[i]];
        }
    }
}

// Two phases: the flux's velocity reconstruct(phi)/eps blended into interFoam's (U on entry)
// by the share lambda of fluxVelocityShare (grit's eps_step::velocity_near_steps).
void velocityNearSteps(const GritOf& s, const scalarField& lambda, volVectorField& U)
{
    if (max(lambda) == 0) return;
    const volVectorField Uflux(fvc::reconstruct(*s.phi)/(*s.eps));
    vectorField& u = U.primitiveFieldRef();
    forAll(u, c)
    {
        u[c] = (1 - lambda[c])*u[c] + lambda[c]*Uflux[c];
    }
}

void recordU(GritOf& s, const SolverPerformance<vector>& sp)
{
    const vector ir = sp.initialResidual();
    const vector fr = sp.finalResidual();
    s.report[0] = cmptMax(ir);
    s.report[1] = cmptMax(fr);
    s.report[2] = cmptMax(sp.nIterations());
}

void recordP(GritOf& s, const SolverPerformance<scalar>& sp, bool firstSolve)
{
    if (firstSolve)
    {
        s.report[3] = sp.initialResidual();
        s.report[4] = sp.finalResidual();
        s.report[5] = sp.nIterations();
    }
    s.report[6] = sp.initialResidual();
    s.report[7] = sp.finalResidual();
    s.report[8] = sp.nIterations();
    s.report[9] += sp.nIterations();
}

void updateDerived(GritOf& s)
{
    const volScalarField& rho = *s.rho;
    *s.p == *s.p_rgh + rho*(*s.gh) + dimensionedScalar("pRef", dimPressure, s.pRef);
    const dimensionedVector g("g", dimAcceleration, s.g);
    const volVectorField& U = *s.U;
    if (s.twoPhase)
    {
        *s.gradP = fvc::grad(*s.p);
        *s.divTau =
            fvc::laplacian(*s.mu, U)
          + fvc::div((*s.mu)*dev2(T(fvc::grad(U))), "div(tauMuT)");
    }
    else
    {
        *s.gradP = stepGrad(s, *s.p_rgh) + rho*g;
        *s.divTau =
            fvc::laplacian(*s.mu, U)
          + fvc::div((*s.mu)*T(fvc::grad(U)), "div(tauMuT)");
    }
}

// Whether this step's void fraction differs from the last one anywhere.
bool epsChanged(const GritOf& s)
{
    const scalarField& e = s.eps->primitiveField();
    const scalarField& e0 = s.eps->oldTime().primitiveField();
    forAll(e, i)
    {
        if (e[i] != e0[i]) return true;
    }
    return false;
}

// Model A's eps.oldTime() from the solid phase's continuity (Eq. 3.13's partner,
// ddt(1 - eps) + div((1 - eps) Us) = 0), grit's native eps_old_from_solid_flux:
//   eps.oldTime() = eps - dt div(phiS),
//   phiS = flux((1 - eps) Us) linear on internal faces; on the fixed-pressure (outlet)
//   patches the owner's outflow max(((1 - eps) Us)_b . Sf, 0) (grains leave through them);
//   none through walls and inlets.
// eps and Us (zero-gradient) must hold this step's exchange.
void epsOldFromSolidFlux(GritOf& s)
{
    const volScalarField& eps = *s.eps;
    surfaceScalarField phiS("phiSolid", fvc::flux((scalar(1) - eps)*(*s.us)));
    surfaceScalarField::Boundary& pb = phiS.boundaryFieldRef();
    forAll(pb, patchi)
    {
        if (s.p_rgh->boundaryField()[patchi].fixesValue())
        {
            pb[patchi] = max(pb[patchi], scalar(0));
        }
        else
        {
            pb[patchi] = 0;
        }
    }
    volScalarField& e0 = s.eps->oldTime();
    e0.primitiveFieldRef() =
        eps.primitiveField()
      - s.mesh->time().deltaTValue()*fvc::surfaceIntegrate(phiS)().primitiveField();
    e0.correctBoundaryConditions();
}

// correctPhi: project phi onto div(phi) = -ddt(eps), keeping the fixed boundary fluxes
// (pcorr zero-gradient there) and pcorr = 0 on the fixed-pressure patches.
void correctPhi(GritOf& s)
{
    fvMesh& mesh = *s.mesh;
    bool hasFixed = false;
    wordList types(s.p_rgh->boundaryField().size(), zeroGradientFvPatchScalarField::typeName);
    forAll(types, patchi)
    {
        const fvPatchScalarField& pp = s.p_rgh->boundaryField()[patchi];
        if (isA<emptyFvPatch>(mesh.boundary()[patchi]))
        {
            types[patchi] = emptyFvPatchScalarField::typeName;
        }
        else if (pp.fixesValue())
        {
            types[patchi] = fixedValueFvPatchScalarField::typeName;
            hasFixed = true;
        }
    }
    if (!hasFixed) return;  // closed domain: no reference, nothing to correct against
    volScalarField pcorr
    (
        IOobject("pcorr", mesh.time().timeName(), mesh),
        mesh,
        dimensionedScalar(dimArea/dimTime, Zero),
        types
    );
    mesh.setFluxRequired(pcorr.name());
    fvScalarMatrix pcorrEqn
    (
        fvm::laplacian(pcorr, "laplacian(pcorr)") == fvc::div(*s.phi) + fvc::ddt(*s.eps)
    );
    pcorrEqn.solve(mesh.solverDict("pcorr"));
    *s.phi -= pcorrEqn.flux();
}

// One (sub-)step of the alpha equation over the time's deltaT, explicit MULES (or interFoam's
// MULESCorr) with the void fraction eps as the "density": eps.oldTime() at its start, eps at
// its end. Leaves its alpha flux in s.alphaPhi.
void alphaStep(GritOf& s, const volScalarField& eps)
{
    const fvMesh& mesh = *s.mesh;
    immiscibleIncompressibleTwoPhaseMixture& mix = *s.mixture;
    volScalarField& alpha1 = mix.alpha1();
    volScalarField& alpha2 = mix.alpha2();
    const surfaceScalarField& phi = *s.phi;

    // Standard face-flux compression coefficient; no compression on boundary faces.
    surfaceScalarField phic(mix.cAlpha()*mag(phi/mesh.magSf()));
    surfaceScalarField::Boundary& phicBf = phic.boundaryFieldRef();
    forAll(phicBf, patchi)
    {
        if (!phicBf[patchi].coupled()) phicBf[patchi] = 0;
    }
    // Continuity defect of phi against this step's void fraction.
    volScalarField::Internal Sp
    (
        IOobject("gritAlphaSp", mesh.time().timeName(), mesh),
        mesh,
        dimensionedScalar(dimless/dimTime, Zero)
    );
    {
        const scalar rDeltaT = 1.0/mesh.time().deltaTValue();
        const scalarField divPhi(fvc::surfaceIntegrate(phi)().primitiveField());
        Sp.field() =
            (eps.primitiveField() - eps.oldTime().primitiveField())*rDeltaT + divPhi;
    }

    const dictionary& alphaControls = mesh.solverDict(alpha1.name());
    const label nAlphaCorr = alphaControls.get<label>("nAlphaCorr");
    const bool MULESCorr = alphaControls.getOrDefault<bool>("MULESCorr", false);
    *s.phiAlpha = phi;
    if (MULESCorr)
    {
        // interFoam's implicit upwind predictor, with eps as the "density" and Sp as in the
        // explicit solve.
        fvScalarMatrix alpha1Eqn
        (
            fv::EulerDdtScheme<scalar>(mesh).fvmDdt(eps, alpha1)
          + fv::gaussConvectionScheme<scalar>(mesh, phi, upwind<scalar>(mesh, phi))
               .fvmDiv(phi, alpha1)
         ==
            fvm::Sp(Sp, alpha1)
        );
        alpha1Eqn.solve();
        *s.alphaPhi = alpha1Eqn.flux();
        alpha2 = scalar(1) - alpha1;
        mix.correct();
    }
    for (label aCorr = 0; aCorr < nAlphaCorr; aCorr++)
    {
        surfaceScalarField phir(phic*mix.nHatf());
        surfaceScalarField alphaPhiUn
        (
            fvc::flux(phi, alpha1, "div(phi,alpha)")
          + fvc::flux(-fvc::flux(-phir, alpha2, "div(phirb,alpha)"), alpha1, "div(phirb,alpha)")
        );
        if (MULESCorr)
        {
            // interFoam's: the high-order flux's difference from the predictor's, limited;
            // the second and later correctors under-relaxed by 1/2.
            surfaceScalarField alphaPhiCorr(alphaPhiUn - *s.alphaPhi);
            volScalarField alpha10("alpha10", alpha1);
            const volScalarField::Internal Su(-Sp*alpha1.internalField());
            MULES::correct(eps, alpha1, alphaPhiUn, alphaPhiCorr, Sp, Su, oneField(), zeroField());
            if (aCorr == 0)
            {
                *s.alphaPhi += alphaPhiCorr;
            }
            else
            {
                alpha1 = 0.5*alpha1 + 0.5*alpha10;
                *s.alphaPhi += 0.5*alphaPhiCorr;
            }
        }
        else
        {
            // nAlphaCorr with MULESCorr off: each corrector solves from alpha1.oldTime()
            // with the fluxes (and interface normal) of the last alpha1.
            *s.alphaPhi = alphaPhiUn;
            MULES::explicitSolve(eps, alpha1, phi, *s.alphaPhi, Sp, zeroField(), oneField(), zeroField());
        }
        alpha2 = scalar(1) - alpha1;
        mix.correct();
    }
}

// The alpha equation in nAlphaSubCycles sub-steps (interFoam's alphaEqnSubCycle.H), eps linear
// in time between the step's two levels; rhoPhi (and the alpha flux) the sub-steps' time
// mean. eps.oldTime() is read before the sub-cycle: inside it the time index moves on, and
// touching eps's old level there would overwrite it.
void solveAlpha(GritOf& s)
{
    const fvMesh& mesh = *s.mesh;
    immiscibleIncompressibleTwoPhaseMixture& mix = *s.mixture;
    volScalarField& alpha1 = mix.alpha1();
    volScalarField& alpha2 = mix.alpha2();
    const surfaceScalarField& phi = *s.phi;
    const label nSub =
        mesh.solverDict(alpha1.name()).getOrDefault<label>("nAlphaSubCycles", 1);
    if (nSub == 1)
    {
        alphaStep(s, *s.eps);
    }
    else
    {
        const scalarField e0(s.eps->oldTime().primitiveField());
        const scalarField e1(s.eps->primitiveField());
        surfaceScalarField alphaPhiSum
        (
            IOobject("gritAlphaPhiSum", mesh.time().timeName(), mesh),
            mesh,
            dimensionedScalar(s.alphaPhi->dimensions(), Zero)
        );
        label k = 0;
        for
        (
            subCycle<volScalarField> alphaSubCycle(alpha1, nSub);
            !(++alphaSubCycle).end();
            ++k
        )
        {
            volScalarField epsSub
            (
                IOobject("gritEpsSub", mesh.time().timeName(), mesh),
                mesh,
                dimensionedScalar(dimless, Zero),
                zeroGradientFvPatchScalarField::typeName
            );
            volScalarField& epsSub0 = epsSub.oldTime();
            const scalar a = scalar(k)/nSub;
            const scalar b = scalar(k + 1)/nSub;
            if (k == 0) epsSub0.primitiveFieldRef() = e0;
            else epsSub0.primitiveFieldRef() = e0 + a*(e1 - e0);
            if (k + 1 == nSub) epsSub.primitiveFieldRef() = e1;
            else epsSub.primitiveFieldRef() = e0 + b*(e1 - e0);
            epsSub0.correctBoundaryConditions();
            epsSub.correctBoundaryConditions();
            alphaStep(s, epsSub);
            alphaPhiSum += (*s.alphaPhi)/scalar(nSub);
        }
        *s.alphaPhi = alphaPhiSum;
    }

    const dimensionedScalar& rho1 = mix.rho1();
    const dimensionedScalar& rho2 = mix.rho2();
    *s.rhoPhi = (*s.alphaPhi)*(rho1 - rho2) + phi*rho2;
    *s.rho == alpha1*rho1 + alpha2*rho2;
    *s.mu == mix.mu();
}

void copyCell(const scalarField& f, double* out)
{
    forAll(f, i) out[i] = f[i];
}
void copyCell(const vectorField& f, double* out)
{
    forAll(f, i)
    {
        out[3*i] = f[i].x();
        out[3*i + 1] = f[i].y();
        out[3*i + 2] = f[i].z();
    }
}

} // namespace


extern "C" {

int grit_of_abi_version(void)
{
    return GRIT_OF_ABI_VERSION;
}

GritOf* grit_of_create(const char* case_dir, char* err, int err_len)
{
    std::unique_ptr<GritOf> h(new GritOf);
    int rc = guarded(h.get(), "grit_of_create", [&]()
    {
        quietFoam();
        if (!std::getenv("WM_PROJECT_DIR"))
        {
            FatalErrorInFunction << "WM_PROJECT_DIR is not set" << exit(FatalError);
        }
        fileName casePath(case_dir);
        if (!casePath.isAbsolute())
        {
            casePath = cwd()/casePath;
        }
        casePath.clean();
        GritOf& s = *h;
        s.runTime.reset
        (
            new Time(Time::controlDictName, casePath.path(), casePath.name(),
                "system", "constant", false, false)
        );
        Time& runTime = *s.runTime;
        s.mesh.reset
        (
            new fvMesh
            (
                IOobject(fvMesh::defaultRegion, runTime.timeName(), runTime, IOobject::MUST_READ)
            )
        );
        fvMesh& mesh = *s.mesh;

        IOdictionary gritDict
        (
            IOobject("gritProperties", runTime.constant(), mesh, IOobject::MUST_READ,
                IOobject::NO_WRITE, false)
        );
        s.twoPhase = gritDict.get<bool>("twoPhase");
        s.correctPhi = gritDict.get<bool>("correctPhi");
        s.pRef = gritDict.get<scalar>("pRef");
        s.ddtCorr = gritDict.get<bool>("ddtCorr");
        s.ddtVoidFraction = gritDict.get<bool>("ddtVoidFraction");
        const word rate = gritDict.get<word>("voidFractionRate");
        if (rate != "positions" && rate != "solidFlux")
        {
            FatalIOErrorInFunction(gritDict)
                << "voidFractionRate must be positions or solidFlux, got " << rate
                << exit(FatalIOError);
        }
        s.solidFluxRate = rate == "solidFlux";
        s.hRefPoint = gritDict.get<vector>("hRefPoint");

        const dictionary& piso = mesh.solutionDict().subDict("PISO");
        s.nCorr = piso.get<label>("nCorrectors");
        s.nNonOrth = piso.get<label>("nNonOrthogonalCorrectors");
        s.momentumPredictor = piso.get<bool>("momentumPredictor");

        {
            uniformDimensionedVectorField gField
            (
                IOobject("g", runTime.constant(), mesh, IOobject::MUST_READ,
                    IOobject::NO_WRITE, false)
            );
            s.g = gField.value();
        }

        s.U.reset(new volVectorField
        (
            IOobject("U", runTime.timeName(), mesh, IOobject::MUST_READ, IOobject::NO_WRITE),
            mesh
        ));
        s.p_rgh.reset(new volScalarField
        (
            IOobject("p_rgh", runTime.timeName(), mesh, IOobject::MUST_READ,
                IOobject::NO_WRITE),
            mesh
        ));
        s.eps.reset(new volScalarField
        (
            IOobject("voidfraction", runTime.timeName(), mesh),
            mesh,
            dimensionedScalar("one", dimless, 1.0),
            zeroGradientFvPatchScalarField::typeName
        ));
        s.ksl.reset(new volScalarField
        (
            IOobject("Ksl", runTime.timeName(), mesh),
            mesh,
            dimensionedScalar(dimDensity/dimTime, Zero),
            zeroGradientFvPatchScalarField::typeName
        ));
        s.us.reset(new volVectorField
        (
            IOobject("Us", runTime.timeName(), mesh),
            mesh,
            dimensionedVector(dimVelocity, Zero),
            zeroGradientFvPatchVectorField::typeName
        ));
        s.fExpl.reset(new volVectorField
        (
            IOobject("fExplicit", runTime.timeName(), mesh),
            mesh,
            dimensionedVector(dimForce/dimVolume, Zero),
            zeroGradientFvPatchVectorField::typeName
        ));
        s.phi.reset(new surfaceScalarField
        (
            IOobject("phi", runTime.timeName(), mesh, IOobject::NO_READ, IOobject::NO_WRITE),
            fvc::interpolate(*s.eps)*fvc::flux(*s.U)
        ));
        setBoundaryFlux(s);

        {
            const dimensionedVector g("g", dimAcceleration, s.g);
            const dimensionedVector x0("hRefPoint", dimLength, s.hRefPoint);
            s.gh.reset(new volScalarField("gh", g & (mesh.C() - x0)));
            s.ghf.reset(new surfaceScalarField("ghf", g & (mesh.Cf() - x0)));
        }

        if (s.twoPhase)
        {
            s.mixture.reset(new immiscibleIncompressibleTwoPhaseMixture(*s.U, *s.phi));
            immiscibleIncompressibleTwoPhaseMixture& mix = *s.mixture;
            volScalarField& alpha1 = mix.alpha1();
            alpha1.oldTime();
            s.rho.reset(new volScalarField
            (
                IOobject("rho", runTime.timeName(), mesh),
                alpha1*mix.rho1() + mix.alpha2()*mix.rho2()
            ));
            s.mu.reset(new volScalarField("mu", mix.mu()));
            s.alphaPhi.reset(new surfaceScalarField
            (
                IOobject("alphaPhi", runTime.timeName(), mesh),
                fvc::flux(*s.phi, alpha1, "div(phi,alpha)")
            ));
            s.phiAlpha.reset(new surfaceScalarField
            (
                IOobject("phiAlpha", runTime.timeName(), mesh),
                *s.phi
            ));
            mesh.setFluxRequired(alpha1.name());
        }
        else
        {
            IOdictionary transport
            (
                IOobject("transportProperties", runTime.constant(), mesh,
                    IOobject::MUST_READ, IOobject::NO_WRITE, false)
            );
            s.rho0 = transport.get<scalar>("rho");
            s.nu0 = transport.get<scalar>("nu");
            s.rho.reset(new volScalarField
            (
                IOobject("rho", runTime.timeName(), mesh),
                mesh,
                dimensionedScalar("rho", dimDensity, s.rho0)
            ));
            s.mu.reset(new volScalarField
            (
                IOobject("mu", runTime.timeName(), mesh),
                mesh,
                dimensionedScalar("mu", dimDensity*dimViscosity, s.rho0*s.nu0)
            ));
        }
        s.rhoPhi.reset(new surfaceScalarField
        (
            IOobject("rhoPhi", runTime.timeName(), mesh),
            fvc::interpolate(*s.rho)*(*s.phi)
        ));
        s.epsRho.reset(new volScalarField
        (
            IOobject("epsRho", runTime.timeName(), mesh),
            (*s.eps)*(*s.rho)
        ));
        // Start old-time tracking of every field whose old value a step needs.
        s.U->oldTime();
        s.phi->oldTime();
        s.eps->oldTime();
        s.epsRho->oldTime();
        mesh.setFluxRequired(s.p_rgh->name());

        s.p.reset(new volScalarField
        (
            IOobject("p", runTime.timeName(), mesh),
            *s.p_rgh + (*s.rho)*(*s.gh) + dimensionedScalar("pRef", dimPressure, s.pRef)
        ));
        s.gradP.reset(new volVectorField
        (
            IOobject("gradP", runTime.timeName(), mesh),
            mesh,
            dimensionedVector(dimPressure/dimLength, Zero)
        ));
        s.divTau.reset(new volVectorField
        (
            IOobject("divTau", runTime.timeName(), mesh),
            mesh,
            dimensionedVector(dimForce/dimVolume, Zero)
        ));
        s.stepPi.setSize(mesh.nCells(), 1.0);
        s.stepRau0.setSize(mesh.nCells(), 1.0);
        s.stepGradEqn.setSize(mesh.nCells(), Zero);
        updateDerived(s);
    });
    if (rc != 0)
    {
        if (err && err_len > 0)
        {
            std::strncpy(err, h->error.c_str(), err_len - 1);
            err[err_len - 1] = '\0';
        }
        // Tear down what was built; a failure here must not take the host down.
        try { h.reset(); } catch (...) { h.release(); }
        return nullptr;
    }
    return h.release();
}

void grit_of_destroy(GritOf* h)
{
    try
    {
        delete h;
    }
    catch (...)
    {
    }
}

const char* grit_of_last_error(const GritOf* h)
{
    return h ? h->error.c_str() : "null handle";
}

int grit_of_sizes(const GritOf* hc, int* out4)
{
    GritOf* h = const_cast<GritOf*>(hc);
    return guarded(h, "grit_of_sizes", [&]()
    {
        out4[0] = h->mesh->nCells();
        out4[1] = h->mesh->nFaces();
        out4[2] = h->mesh->nInternalFaces();
        out4[3] = h->twoPhase ? 1 : 0;
    });
}

double grit_of_time(const GritOf* h)
{
    return h ? h->runTime->value() : 0.0;
}

int grit_of_set_dt(GritOf* h, double dt)
{
    return guarded(h, "grit_of_set_dt", [&]()
    {
        if (!(dt > 0))
        {
            FatalErrorInFunction << "dt must be > 0, got " << dt << exit(FatalError);
        }
        h->runTime->setDeltaT(dt, false);
    });
}

int grit_of_pre_solve
(
    GritOf* h,
    const double* epsIn,
    const double* kslIn,
    const double* fIn,
    const double* usIn
)
{
    return guarded(h, "grit_of_pre_solve", [&]()
    {
        GritOf& s = *h;
        Time& runTime = *s.runTime;
        ++runTime;
        for (double& r : s.report) r = 0;
        const label n = s.mesh->nCells();

        scalarField& e = s.eps->primitiveFieldRef();
        forAll(e, i) e[i] = epsIn[i];
        s.eps->correctBoundaryConditions();
        scalarField& k = s.ksl->primitiveFieldRef();
        vectorField& f = s.fExpl->primitiveFieldRef();
        vectorField& u = s.us->primitiveFieldRef();
        for (label i = 0; i < n; i++)
        {
            k[i] = kslIn[i];
            f[i] = vector(fIn[3*i], fIn[3*i + 1], fIn[3*i + 2]);
            u[i] = vector(usIn[3*i], usIn[3*i + 1], usIn[3*i + 2]);
        }
        s.ksl->correctBoundaryConditions();
        s.fExpl->correctBoundaryConditions();
        s.us->correctBoundaryConditions();

        // eps.oldTime() (see the top of this file). With the previous exchange's, the first
        // step starts from its void fraction at both time levels (no ddt(eps) kick); without
        // ddtVoidFraction every step does (eps frozen over the step). The solid flux needs no
        // previous exchange and holds from the first step on.
        const bool solidFlux = s.ddtVoidFraction && s.solidFluxRate;
        const bool frozen = !s.ddtVoidFraction || (s.first && !solidFlux);
        if (frozen)
        {
            volScalarField& e0 = s.eps->oldTime();
            e0.primitiveFieldRef() = e;
            e0.correctBoundaryConditions();
        }
        else if (solidFlux)
        {
            epsOldFromSolidFlux(s);
        }

        // Touch U so that its old time is this step's start value.
        s.U->oldTime();
        setBoundaryFlux(s);

        if (frozen || solidFlux)
        {
            // ddt(eps rho, U)'s old level follows eps.oldTime() (rho is the step start's).
            s.epsRho->oldTime() == s.eps->oldTime()*(*s.rho);
        }
        if (s.twoPhase)
        {
            // First step (the initial flux need not satisfy continuity) and whenever the
            // void fraction changed in this step or the last: an exact, input-only decision,
            // the same in both backends.
            const bool changed = epsChanged(s);
            if (s.correctPhi && (s.first || changed || s.epsChangedLast))
            {
                correctPhi(s);
            }
            s.epsChangedLast = changed;
            solveAlpha(s);
        }
        else
        {
            *s.rhoPhi = dimensionedScalar("rho", dimDensity, s.rho0)*(*s.phi);
        }
        *s.epsRho == (*s.eps)*(*s.rho);
        s.first = false;
    });
}

int grit_of_momentum_predictor(GritOf* h)
{
    return guarded(h, "grit_of_momentum_predictor", [&]()
    {
        GritOf& s = *h;
        const fvMesh& mesh = *s.mesh;
        volVectorField& U = *s.U;
        const volScalarField& eps = *s.eps;
        const volScalarField epsMu("epsMu", eps*(*s.mu));

        tmp<fvVectorMatrix> tUEqn
        (
            fvm::ddt(*s.epsRho, U)
          + fvm::div(*s.rhoPhi, U, "div(rhoPhi,U)")
          - fvm::laplacian(epsMu, U, "laplacian(epsMu,U)")
          + fvm::Sp(*s.ksl, U)
         ==
            (*s.ksl)*(*s.us) + *s.fExpl
        );
        tUEqn.ref() -= fvc::div(epsMu*dev2(T(fvc::grad(U))), "div(tauMuT)");
        s.UEqn.reset(new fvVectorMatrix(tUEqn()));
        tUEqn.clear();

        if (s.momentumPredictor)
        {
            SolverPerformance<vector> sp;
            if (s.twoPhase)
            {
                sp = solve
                (
                    *s.UEqn
                 ==
                    eps*fvc::reconstruct
                    (
                        (
                            s.mixture->surfaceTensionForce()
                          - (*s.ghf)*fvc::snGrad(*s.rho)
                          - fvc::snGrad(*s.p_rgh)
                        )*mesh.magSf()
                    )
                );
            }
            else
            {
                sp = solve(*s.UEqn == -eps*stepGrad(s, *s.p_rgh));
            }
            recordU(s, sp);
        }
    });
}

int grit_of_pressure_corrector(GritOf* h)
{
    return guarded(h, "grit_of_pressure_corrector", [&]()
    {
        GritOf& s = *h;
        if (!s.UEqn)
        {
            FatalErrorInFunction << "called before grit_of_momentum_predictor"
                << exit(FatalError);
        }
        const fvMesh& mesh = *s.mesh;
        volVectorField& U = *s.U;
        volScalarField& p_rgh = *s.p_rgh;
        const volScalarField& eps = *s.eps;
        fvVectorMatrix& UEqn = *s.UEqn;
        bool firstSolve = true;

        for (label corr = 0; corr < s.nCorr; corr++)
        {
            const volScalarField rAU("rAU", 1.0/UEqn.A());
            const surfaceScalarField epsf("epsf", fvc::interpolate(eps));
            surfaceScalarField Dp("Dp", fvc::interpolate(eps*eps*rAU));
            const volVectorField HbyA
            (
                "HbyA",
                s.twoPhase ? constrainHbyA(rAU*UEqn.H(), U, p_rgh) : tmp<volVectorField>(rAU*UEqn.H())
            );
            surfaceScalarField phiHbyA("phiHbyA", epsf*fvc::flux(HbyA));
            {
                const scalarField A(UEqn.A());
                const scalarField& e = eps.primitiveField();
                const scalarField& k = s.ksl->primitiveField();
                forAll(A, i)
                {
                    const scalar a0 = A[i] - k[i];
                    s.stepPi[i] = e[i]*a0/A[i];
                    s.stepRau0[i] = e[i]/a0;
                }
                const EpsStepFaces faces{mesh, s.stepPi, s.stepRau0};
                const vectorField& Sf = mesh.Sf().primitiveField();
                const vectorField& h = HbyA.primitiveField();
                forAll(mesh.owner(), f)
                {
                    const label o = mesh.owner()[f];
                    const label n = mesh.neighbour()[f];
                    const scalar wq = faces.fluxWeight(f);
                    Dp.primitiveFieldRef()[f] = faces.diffusivity(f);
                    phiHbyA.primitiveFieldRef()[f] =
                        (wq*e[o]*h[o] + (1 - wq)*e[n]*h[n]) & Sf[f];
                }
            }
            const scalarField share(fluxVelocityShare(s));
            if (s.ddtCorr)
            {
                surfaceScalarField corr
                (
                    "gritDdtCorr",
                    epsf*fvc::interpolate(*s.rho*rAU)*ddtCorrFlux(s, !s.twoPhase)
                );
                keepDdtCorrOffFluxVelocity(mesh, share, corr);
                phiHbyA += corr;
            }
            tmp<surfaceScalarField> tphig;
            if (s.twoPhase)
            {
                tphig = tmp<surfaceScalarField>::New
                (
                    "phig",
                    Dp
                   *(s.mixture->surfaceTensionForce() - (*s.ghf)*fvc::snGrad(*s.rho))
                   *mesh.magSf()
                );
                phiHbyA += tphig();
            }
            setFluxPressureGradient(s, phiHbyA, Dp);

            for (label nonOrth = 0; nonOrth <= s.nNonOrth; nonOrth++)
            {
                fvScalarMatrix pEqn
                (
                    fvm::laplacian(Dp, p_rgh, "laplacian(Dp,p_rgh)")
                 ==
                    fvc::div(phiHbyA) + fvc::ddt(eps)
                );
                // The step's last pressure solve with p_rghFinal's controls, as interFoam's
                // p_rgh.select(pimple.finalInnerIter()).
                const bool finalSolve = corr == s.nCorr - 1 && nonOrth == s.nNonOrth;
                recordP(s, pEqn.solve(mesh.solverDict(p_rgh.select(finalSolve))), firstSolve);
                firstSolve = false;
                if (nonOrth == s.nNonOrth)
                {
                    *s.phi = phiHbyA - pEqn.flux();
                    if (s.twoPhase)
                    {
                        U = HbyA + rAU*eps*fvc::reconstruct((tphig() - pEqn.flux())/Dp);
                        velocityNearSteps(s, share, U);
                    }
                    else
                    {
                        s.stepGradEqn =
                            ((HbyA - U)/(rAU*eps))().primitiveField();
                        U = fvc::reconstruct(*s.phi)/eps;
                    }
                    U.correctBoundaryConditions();
                }
            }
        }
        s.UEqn.reset();
    });
}

int grit_of_post_solve(GritOf* h, double* report, int n)
{
    return guarded(h, "grit_of_post_solve", [&]()
    {
        GritOf& s = *h;
        const fvMesh& mesh = *s.mesh;
        updateDerived(s);
        const scalar dt = mesh.time().deltaTValue();
        const scalarField& V = mesh.V();
        const scalarField& e = s.eps->primitiveField();
        const scalarField& e0 = s.eps->oldTime().primitiveField();
        const scalarField divPhi(fvc::surfaceIntegrate(*s.phi)().primitiveField());
        const scalarField sumMagPhi(fvc::surfaceSum(mag(*s.phi))().primitiveField());
        scalar cont = 0, co = 0;
        forAll(V, i)
        {
            cont = max(cont, mag((divPhi[i] + (e[i] - e0[i])/dt)*dt));
            co = max(co, 0.5*sumMagPhi[i]/V[i]*dt);
        }
        s.report[10] = cont;
        s.report[11] = co;
        if (s.twoPhase)
        {
            const scalarField& a = s.mixture->alpha1().primitiveField();
            s.report[12] = min(a);
            s.report[13] = max(a);
            s.report[14] = sum(e*a*V);
            s.report[15] = sum(e*(1 - a)*V);
        }
        else
        {
            s.report[12] = 1;
            s.report[13] = 1;
            s.report[14] = sum(e*V);
            s.report[15] = 0;
        }
        for (int i = 0; i < n && i < GRIT_OF_REPORT_LEN; i++) report[i] = s.report[i];
    });
}

int grit_of_get_cell_field(const GritOf* hc, const char* name, double* out, int n_values)
{
    GritOf* h = const_cast<GritOf*>(hc);
    return guarded(h, "grit_of_get_cell_field", [&]()
    {
        const GritOf& s = *h;
        const fvMesh& mesh = *s.mesh;
        const std::string nm(name);
        const label n = mesh.nCells();
        auto need = [&](label k)
        {
            if (n_values != k*n)
            {
                FatalErrorInFunction << "field " << nm << " has " << k*n
                    << " values, buffer holds " << n_values << exit(FatalError);
            }
        };
        if (nm == "U") { need(3); copyCell(s.U->primitiveField(), out); }
        else if (nm == "grad_p") { need(3); copyCell(s.gradP->primitiveField(), out); }
        else if (nm == "div_tau") { need(3); copyCell(s.divTau->primitiveField(), out); }
        else if (nm == "C") { need(3); copyCell(mesh.C().primitiveField(), out); }
        else if (nm == "p") { need(1); copyCell(s.p->primitiveField(), out); }
        else if (nm == "p_rgh") { need(1); copyCell(s.p_rgh->primitiveField(), out); }
        else if (nm == "V") { need(1); copyCell(mesh.V().field(), out); }
        else if (nm == "rho") { need(1); copyCell(s.rho->primitiveField(), out); }
        else if (nm == "mu") { need(1); copyCell(s.mu->primitiveField(), out); }
        else if (nm == "eps") { need(1); copyCell(s.eps->primitiveField(), out); }
        else if (nm == "alpha")
        {
            need(1);
            if (!s.twoPhase)
            {
                FatalErrorInFunction << "a one-phase run has no alpha" << exit(FatalError);
            }
            copyCell(s.mixture->alpha1().primitiveField(), out);
        }
        else
        {
            FatalErrorInFunction << "unknown cell field " << nm << exit(FatalError);
        }
    });
}

int grit_of_set_cell_field(GritOf* h, const char* name, const double* v, int n_values)
{
    return guarded(h, "grit_of_set_cell_field", [&]()
    {
        GritOf& s = *h;
        const fvMesh& mesh = *s.mesh;
        const std::string nm(name);
        const label n = mesh.nCells();
        if (!s.first)
        {
            FatalErrorInFunction << "initial field " << nm << " set after the first step"
                << exit(FatalError);
        }
        if (nm == "U")
        {
            if (n_values != 3*n) FatalErrorInFunction << "U needs 3 n values" << exit(FatalError);
            vectorField& u = s.U->primitiveFieldRef();
            forAll(u, i) u[i] = vector(v[3*i], v[3*i + 1], v[3*i + 2]);
            s.U->correctBoundaryConditions();
            *s.phi = fvc::interpolate(*s.eps)*fvc::flux(*s.U);
            setBoundaryFlux(s);
        }
        else if (nm == "alpha")
        {
            if (!s.twoPhase) FatalErrorInFunction << "a one-phase run has no alpha" << exit(FatalError);
            if (n_values != n) FatalErrorInFunction << "alpha needs n values" << exit(FatalError);
            volScalarField& a = s.mixture->alpha1();
            scalarField& af = a.primitiveFieldRef();
            forAll(af, i) af[i] = v[i];
            a.correctBoundaryConditions();
            s.mixture->alpha2() = scalar(1) - a;
            s.mixture->correct();
            *s.rho == a*s.mixture->rho1() + s.mixture->alpha2()*s.mixture->rho2();
            *s.mu == s.mixture->mu();
            *s.epsRho == (*s.eps)*(*s.rho);
        }
        else
        {
            FatalErrorInFunction << "cannot set cell field " << nm << exit(FatalError);
        }
        updateDerived(s);
    });
}

int grit_of_get_face_flux(const GritOf* hc, const char* name, double* out, int n_values)
{
    GritOf* h = const_cast<GritOf*>(hc);
    return guarded(h, "grit_of_get_face_flux", [&]()
    {
        const GritOf& s = *h;
        const fvMesh& mesh = *s.mesh;
        const std::string nm(name);
        if (n_values != mesh.nFaces())
        {
            FatalErrorInFunction << "face flux needs " << mesh.nFaces() << " values"
                << exit(FatalError);
        }
        const surfaceScalarField* f = nullptr;
        if (nm == "phi") f = s.phi.get();
        else if (nm == "alphaPhi")
        {
            if (!s.twoPhase) FatalErrorInFunction << "a one-phase run has no alphaPhi" << exit(FatalError);
            f = s.alphaPhi.get();
        }
        else if (nm == "phiAlpha")
        {
            if (!s.twoPhase) FatalErrorInFunction << "a one-phase run has no phiAlpha" << exit(FatalError);
            f = s.phiAlpha.get();
        }
        else FatalErrorInFunction << "unknown face flux " << nm << exit(FatalError);
        for (label i = 0; i < mesh.nFaces(); i++) out[i] = 0;
        forAll(f->primitiveField(), i) out[i] = f->primitiveField()[i];
        forAll(f->boundaryField(), patchi)
        {
            const label start = mesh.boundaryMesh()[patchi].start();
            const scalarField& pf = f->boundaryField()[patchi];
            forAll(pf, i) out[start + i] = pf[i];
        }
    });
}

} // extern "C"
