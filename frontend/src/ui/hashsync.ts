// The URL hash follows the committed design (replaceState: no history entry per change); a hash the user edits
// or pastes is read back into the design.

import { decodeDesign, encodeDesign } from "../hash";
import type { DesignSpec, DesignState } from "../state";

export class HashSync {
  private written = "";

  constructor(private readonly defaults: DesignState, private readonly spec: DesignSpec) {}

  /** The design the page's hash describes, with what in it was ignored. */
  read(): { design: DesignState; problems: string[] } {
    return decodeDesign(location.hash, this.defaults, this.spec);
  }

  write(design: DesignState): void {
    const hash = encodeDesign(design);
    if (hash === this.written) return;
    this.written = hash;
    history.replaceState(null, "", hash);
  }

  /** Call `apply` with the design of a hash changed from outside the app. */
  listen(apply: (decoded: { design: DesignState; problems: string[] }) => void): void {
    window.addEventListener("hashchange", () => {
      if (location.hash !== this.written) apply(this.read());
    });
  }
}
