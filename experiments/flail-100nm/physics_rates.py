"""The 100 N·m bests replayed in PyBullet at other physics rates: distance, highest centre of
mass and fastest joint (the README's *Why not stronger* figures).

    .venv/bin/python experiments/flail-100nm/physics_rates.py > experiments/flail-100nm/physics_rates.txt
"""

from pathlib import Path

import numpy as np

from optimizers.common import load_controller

HERE = Path(__file__).resolve().parent
BESTS = [HERE / "ga-integral-seed0" / "best.json", HERE.parent / "flail-100nm-distance" / "ga-distance-seed0" / "best.json"]


def main() -> None:
    for best in BESTS:
        controller, problem = load_controller(best)
        print(f"{best.parent.parent.name}/{best.parent.name} (fitness {problem.fitness})")
        actions = controller.actions(np.arange(problem.episode_steps) / problem.control_hz)
        for hz in (240, 480, 960):
            env = problem.with_env_kwargs(physics_hz=hz).make_env().unwrapped
            obs, info = env.reset(seed=0)
            top, fastest = 0.0, 0.0
            for a in actions:
                obs, _, terminated, _, info = env.step(a)
                top, fastest = max(top, float(info["com"][2])), max(fastest, float(np.abs(obs[20:40]).max()))
                if terminated:
                    break
            env.close()
            print(f"  physics_hz {hz}: distance {info['distance']:.3f} m, energy {info['energy']:.0f} N·m·s, "
                  f"efficiency {info['efficiency']:.4g}, highest centre of mass {top:.2f} m, fastest joint {fastest:.0f} rad/s")


if __name__ == "__main__":
    main()
